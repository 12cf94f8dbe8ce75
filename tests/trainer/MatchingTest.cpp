// The Hungarian solver of ProtoOcc's query matching (trainer/src/protoocc/Matching.hpp) against
// two independent computations: every assignment by brute force on small matrices, and scipy's
// linear_sum_assignment (tests/trainer/assignment_oracle.py) on ProtoOcc's own shapes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <sstream>

#include "TestUtil.hpp"
#include "eval/PythonOracle.hpp"
#include "occ/io/Files.hpp"
#include "protoocc/Matching.hpp"

namespace occ::train {
namespace {

std::vector<double> RandomCosts(int rows, int cols, std::mt19937& rng, bool integers) {
    std::uniform_real_distribution<double> real(-3.0, 7.0);
    std::uniform_int_distribution<int> small(0, 3);
    std::vector<double> c(static_cast<std::size_t>(rows * cols));
    for (double& x : c) x = integers ? small(rng) : real(rng);
    return c;
}

double Total(const std::vector<double>& c, int cols, const std::vector<std::pair<int, int>>& p) {
    double t = 0;
    for (const auto& [r, k] : p) t += c[static_cast<std::size_t>(r * cols + k)];
    return t;
}

// The smallest total over every way to pick min(rows, cols) pairs, by enumerating permutations of
// the larger side.
double BruteForce(const std::vector<double>& c, int rows, int cols) {
    const bool by_rows = rows <= cols;
    const int small = by_rows ? rows : cols, large = by_rows ? cols : rows;
    std::vector<int> perm(static_cast<std::size_t>(large));
    std::iota(perm.begin(), perm.end(), 0);
    double best = std::numeric_limits<double>::infinity();
    do {
        double t = 0;
        for (int s = 0; s < small; ++s) {
            const int l = perm[static_cast<std::size_t>(s)];
            t += by_rows ? c[static_cast<std::size_t>(s * cols + l)]
                         : c[static_cast<std::size_t>(l * cols + s)];
        }
        best = std::min(best, t);
    } while (std::next_permutation(perm.begin(), perm.end()));
    return best;
}

void ExpectValid(const std::vector<std::pair<int, int>>& p, int rows, int cols) {
    ASSERT_EQ(p.size(), static_cast<std::size_t>(std::min(rows, cols)));
    std::vector<char> row_used(static_cast<std::size_t>(rows)),
        col_used(static_cast<std::size_t>(cols));
    for (std::size_t i = 0; i < p.size(); ++i) {
        if (i > 0) {
            EXPECT_LT(p[i - 1].first, p[i].first) << "sorted by row";
        }
        EXPECT_FALSE(row_used[static_cast<std::size_t>(p[i].first)]++);
        EXPECT_FALSE(col_used[static_cast<std::size_t>(p[i].second)]++);
    }
}

TEST(Assignment, EqualsTheBruteForceOptimumOnEverySmallShape) {
    std::mt19937 rng(7);
    for (int rows = 1; rows <= 6; ++rows)
        for (int cols = 1; cols <= 6; ++cols)
            for (const bool integers : {false, true})
                for (int trial = 0; trial < 5; ++trial) {
                    const std::vector<double> c = RandomCosts(rows, cols, rng, integers);
                    const auto p = SolveAssignment(c, rows, cols);
                    ExpectValid(p, rows, cols);
                    EXPECT_NEAR(Total(c, cols, p), BruteForce(c, rows, cols), 1e-9)
                        << rows << " x " << cols;
                }
}

TEST(Assignment, AgreesWithScipyOnProtoOccsShapes) {
    OCCNL_NEEDS(std::system("/usr/bin/python3 -c 'import scipy.optimize' > /dev/null 2>&1") == 0,
                "python3-scipy is needed (scripts/setup.sh)");
    std::mt19937 rng(11);
    std::vector<std::vector<double>> costs;
    std::vector<std::pair<int, int>> shapes;
    std::vector<std::string> lines;
    // 20 queries (and the 3 x 20 of two noisy groups beside them) x the classes of a scene.
    for (const int queries : {20, 60})
        for (const int present : {1, 2, 5, 12, 20})
            for (int trial = 0; trial < 4; ++trial) {
                for (const bool transposed : {false, true}) {
                    const int rows = transposed ? present : queries;
                    const int cols = transposed ? queries : present;
                    costs.push_back(RandomCosts(rows, cols, rng, false));
                    shapes.emplace_back(rows, cols);
                    std::ostringstream line;
                    line.precision(17);
                    line << rows << " " << cols;
                    for (const double x : costs.back()) line << " " << x;
                    lines.push_back(line.str());
                }
            }
    test::TempDir d;
    const std::string script =
        io::ReadText(std::string(OCCNL_TESTS_DIR) + "/trainer/assignment_oracle.py");
    const std::vector<std::string> out = test::PythonLines(d, script, lines);
    ASSERT_EQ(out.size(), lines.size());
    for (std::size_t m = 0; m < lines.size(); ++m) {
        const auto [rows, cols] = shapes[m];
        const auto p = SolveAssignment(costs[m], rows, cols);
        std::istringstream want(out[m]);
        double total = 0;
        want >> total;
        std::vector<std::pair<int, int>> scipy;
        int r = 0, c = 0;
        while (want >> r >> c) scipy.emplace_back(r, c);
        EXPECT_NEAR(Total(costs[m], cols, p), total, 1e-9) << rows << " x " << cols;
        EXPECT_EQ(p, scipy) << rows << " x " << cols;  // continuous costs: one optimum
    }
}

TEST(Assignment, RefusesCostsThatAreNotFiniteOrDoNotFitTheShape) {
    EXPECT_NE(test::ErrorOf([] {
                  SolveAssignment({1, 2, 3}, 2, 2);
              }).find("3 costs for a 2 x 2"),
              std::string::npos);
    EXPECT_NE(test::ErrorOf([] {
                  SolveAssignment({1, std::nan(""), 3, 4}, 2, 2);
              }).find("cost (0, 1) is not finite"),
              std::string::npos);
    EXPECT_TRUE(SolveAssignment({}, 0, 5).empty());
}

}  // namespace
}  // namespace occ::train
