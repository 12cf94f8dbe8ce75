// The metric formulas on a hand-built matrix, and the float details (numpy's mean, PyYAML's float
// text) against Python itself.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <random>
#include <sstream>

#include "PythonOracle.hpp"
#include "TestUtil.hpp"
#include "occ/eval/Scores.hpp"
#include "occ/io/ClassTableIo.hpp"

namespace occ::eval {
namespace {

ConfusionMatrix HandMatrix() {
    ConfusionMatrix conf;  // conf[pred][gt]
    conf.Add(0, 0, 100);
    conf.Add(1, 1, 6);
    conf.Add(1, 0, 2);   // car predicted on empty
    conf.Add(0, 1, 1);   // empty predicted on car
    conf.Add(9, 9, 10);  // road
    conf.Add(11, 9, 5);  // sidewalk predicted on road
    conf.Add(11, 11, 3);
    return conf;
}

TEST(Score, HandComputedMatrix) {
    const SscScores s = Score(HandMatrix());
    EXPECT_EQ(s.evaluated, 127u);
    const ClassScore& car = s.classes[1];
    EXPECT_EQ(car.tp, 6u);
    EXPECT_EQ(car.fp, 2u);
    EXPECT_EQ(car.fn, 1u);
    EXPECT_NEAR(car.iou, 6.0 / 9.0, 1e-14);
    EXPECT_NEAR(s.classes[9].iou, 10.0 / 15.0, 1e-14);
    EXPECT_NEAR(s.classes[11].iou, 3.0 / 8.0, 1e-14);
    EXPECT_NEAR(s.classes[0].iou, 100.0 / 103.0, 1e-14);
    // Absent classes count 0 in the mean over the 19 classes.
    EXPECT_EQ(s.classes[5].iou, 0.0);
    EXPECT_NEAR(s.iou_mean, (6.0 / 9.0 + 10.0 / 15.0 + 3.0 / 8.0) / 19.0, 1e-14);
    // Completion: occupied-vs-occupied 24 of the 27 voxels that are not empty-empty.
    EXPECT_NEAR(s.iou_completion, 24.0 / 27.0, 1e-14);
    EXPECT_NEAR(s.precision, 24.0 / 26.0, 1e-7);
    EXPECT_NEAR(s.recall, 24.0 / 25.0, 1e-7);
    // The float32 epsilon of evaluate_completion.py is in the denominators.
    EXPECT_LT(s.precision, 24.0 / 26.0);
    EXPECT_EQ(s.precision, 24.0 / (26.0 + static_cast<double>(1.1920928955078125e-07)));
}

TEST(Score, EmptyMatrixIsNanCompletionAndZeroIous) {
    const SscScores s = Score(ConfusionMatrix{});
    EXPECT_TRUE(std::isnan(s.iou_completion));
    EXPECT_EQ(s.iou_mean, 0.0);
    EXPECT_EQ(s.precision, 0.0);
}

TEST(NumpyMean, MatchesNumpyBitForBit) {
    OCCNL_NEEDS(test::HavePythonOracle(), "/usr/bin/python3 with numpy");
    test::TempDir dir;
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::vector<std::vector<double>> sets;
    std::vector<std::string> input;
    for (int t = 0; t < 200; ++t) {
        const std::size_t n = 1 + static_cast<std::size_t>(t % 40);
        std::vector<double> v(n);
        for (double& x : v) x = std::pow(u(rng), 3.0) * (t % 3 == 0 ? 1e6 : 1.0);
        std::ostringstream line;
        for (std::size_t i = 0; i < n; ++i) line << (i ? " " : "") << std::hexfloat << v[i];
        input.push_back(line.str());
        sets.push_back(v);
    }
    const std::vector<std::string> means =
        test::PythonLines(dir,
                          "import numpy as np,sys\n"
                          "out=open(sys.argv[2],'w')\n"
                          "for line in open(sys.argv[1]):\n"
                          "  a=np.array([float.fromhex(x) for x in line.split()])\n"
                          "  out.write(float(a.mean()).hex()+'\\n')\n",
                          input);
    ASSERT_EQ(means.size(), sets.size());
    int naive_differs = 0;
    for (std::size_t s = 0; s < sets.size(); ++s) {
        const std::vector<double>& v = sets[s];
        const double want = std::strtod(means[s].c_str(), nullptr);
        EXPECT_EQ(NumpyMean(v.data(), v.size()), want) << "n = " << v.size();
        double naive = 0.0;
        for (const double x : v) naive += x;
        if (naive / static_cast<double>(v.size()) != want) ++naive_differs;
    }
    EXPECT_GT(naive_differs, 0) << "the test data should tell pairwise from naive summation";
}

TEST(YamlFloat, MatchesPyYaml) {
    OCCNL_NEEDS(test::HavePythonOracle(), "/usr/bin/python3 with PyYAML");
    test::TempDir dir;
    std::vector<double> values = {0.0,          1.0,       0.5,       0.1,       1e-4,
                                  1e-5,         1.5e-5,    0.000123,  123.25,    1e15,
                                  1e16,         2.5e16,    1e100,     1e-300,    0.3333333333333333,
                                  std::nan(""), 1.0 / 3.0, 2.0 / 3.0, 0.1 + 0.2, 12345678.9};
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int i = 0; i < 300; ++i) values.push_back(std::pow(u(rng), 1 + i % 9));
    std::vector<std::string> input;
    for (const double v : values) {
        std::ostringstream line;
        line << std::hexfloat << v;
        input.push_back(line.str());
    }
    const std::vector<std::string> out =
        test::PythonLines(dir,
                          "import yaml,sys\n"
                          "out=open(sys.argv[2],'w')\n"
                          "for line in open(sys.argv[1]):\n"
                          "  s=line.strip(); v=float('nan') if 'nan' in s else float.fromhex(s)\n"
                          "  out.write(yaml.dump({'k': v}, default_flow_style=False)[3:])\n",
                          input);
    ASSERT_EQ(out.size(), values.size());
    for (std::size_t i = 0; i < values.size(); ++i)
        EXPECT_EQ(YamlFloat(values[i]), out[i]) << std::hexfloat << values[i];
}

TEST(OfficialScoresTxt, SortedKeysWithOfficialNames) {
    const std::string txt = OfficialScoresTxt(Score(HandMatrix()), io::DefaultClassTable());
    std::istringstream in(txt);
    std::vector<std::string> keys;
    std::string line;
    while (std::getline(in, line)) keys.push_back(line.substr(0, line.find(':')));
    ASSERT_EQ(keys.size(), 21u);
    EXPECT_TRUE(std::is_sorted(keys.begin(), keys.end()));
    // 6 / (9 + 1e-15): the epsilon moves the last digit (Python: 0.6666666666666665).
    EXPECT_NE(txt.find("iou_car: 0.6666666666666665\n"), std::string::npos) << txt;
    EXPECT_NE(txt.find("iou_traffic-sign: 0.0\n"), std::string::npos) << txt;
    EXPECT_NE(txt.find("iou_completion: 0.8888888888888888\n"), std::string::npos) << txt;
}

}  // namespace
}  // namespace occ::eval
