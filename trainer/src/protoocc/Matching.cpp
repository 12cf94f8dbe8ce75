#include "protoocc/Matching.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "occ/core/Error.hpp"

namespace occ::train {

namespace {

// Shortest augmenting paths with row and column potentials (the Hungarian method in the
// O(n^2 m) form of Kuhn-Munkres with Dijkstra-like steps), for n <= m: every row is assigned.
// a(i, j) is the cost of row i, column j (0-based).
template <typename Cost>
std::vector<int> AssignRows(int n, int m, const Cost& a) {
    const double inf = std::numeric_limits<double>::infinity();
    // 1-based potentials; column 0 is the virtual start of each augmenting path.
    std::vector<double> u(static_cast<std::size_t>(n) + 1, 0.0),
        v(static_cast<std::size_t>(m) + 1, 0.0);
    std::vector<int> row_of(static_cast<std::size_t>(m) + 1, 0),
        way(static_cast<std::size_t>(m) + 1, 0);
    for (int i = 1; i <= n; ++i) {
        row_of[0] = i;
        int j0 = 0;
        std::vector<double> min_to(static_cast<std::size_t>(m) + 1, inf);
        std::vector<char> used(static_cast<std::size_t>(m) + 1, 0);
        do {
            used[static_cast<std::size_t>(j0)] = 1;
            const int i0 = row_of[static_cast<std::size_t>(j0)];
            double delta = inf;
            int j1 = 0;
            for (int j = 1; j <= m; ++j) {
                const auto sj = static_cast<std::size_t>(j);
                if (used[sj]) continue;
                const double reduced = a(i0 - 1, j - 1) - u[static_cast<std::size_t>(i0)] - v[sj];
                if (reduced < min_to[sj]) {
                    min_to[sj] = reduced;
                    way[sj] = j0;
                }
                if (min_to[sj] < delta) {
                    delta = min_to[sj];
                    j1 = j;
                }
            }
            for (int j = 0; j <= m; ++j) {
                const auto sj = static_cast<std::size_t>(j);
                if (used[sj]) {
                    u[static_cast<std::size_t>(row_of[sj])] += delta;
                    v[sj] -= delta;
                } else {
                    min_to[sj] -= delta;
                }
            }
            j0 = j1;
        } while (row_of[static_cast<std::size_t>(j0)] != 0);
        do {  // flip the path back to its start
            const int j1 = way[static_cast<std::size_t>(j0)];
            row_of[static_cast<std::size_t>(j0)] = row_of[static_cast<std::size_t>(j1)];
            j0 = j1;
        } while (j0 != 0);
    }
    std::vector<int> col_of_row(static_cast<std::size_t>(n), -1);
    for (int j = 1; j <= m; ++j)
        if (row_of[static_cast<std::size_t>(j)] != 0)
            col_of_row[static_cast<std::size_t>(row_of[static_cast<std::size_t>(j)] - 1)] = j - 1;
    return col_of_row;
}

}  // namespace

std::vector<std::pair<int, int>> SolveAssignment(const std::vector<double>& cost, int rows,
                                                 int cols) {
    if (rows < 0 || cols < 0 ||
        cost.size() != static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols))
        Fail("SolveAssignment: ", cost.size(), " costs for a ", rows, " x ", cols, " matrix");
    for (std::size_t k = 0; k < cost.size(); ++k)
        if (!std::isfinite(cost[k]))
            Fail("SolveAssignment: cost (", k / static_cast<std::size_t>(cols), ", ",
                 k % static_cast<std::size_t>(cols), ") is not finite (", cost[k], ")");
    std::vector<std::pair<int, int>> pairs;
    if (rows == 0 || cols == 0) return pairs;
    const auto at = [&](int r, int c) {
        return cost[static_cast<std::size_t>(r) * static_cast<std::size_t>(cols) +
                    static_cast<std::size_t>(c)];
    };
    if (rows <= cols) {
        const std::vector<int> col = AssignRows(rows, cols, at);
        for (int r = 0; r < rows; ++r) pairs.emplace_back(r, col[static_cast<std::size_t>(r)]);
    } else {  // more rows than columns: assign every column to a row (the transpose)
        const std::vector<int> row = AssignRows(cols, rows, [&](int c, int r) { return at(r, c); });
        for (int c = 0; c < cols; ++c) pairs.emplace_back(row[static_cast<std::size_t>(c)], c);
        std::sort(pairs.begin(), pairs.end());
    }
    return pairs;
}

}  // namespace occ::train
