// `occnl eval` end to end: the table, scores.json and the official scores.txt, and a broken
// submission's one-line error.
#include <gtest/gtest.h>

#include "EvalFixture.hpp"
#include "PythonOracle.hpp"
#include "ToolRunner.hpp"

namespace occ {
namespace {

namespace fs = std::filesystem;

TEST(EvalTool, WritesTheTableJsonAndOfficialScores) {
    test::TempDir d;
    test::WriteEvalSequence(d / "kitti", d / "pred", "08", {0, 5, 10}, 4);
    const test::RunResult r =
        test::RunTool("eval --dataset " + (d / "kitti").string() + " --predictions " +
                      (d / "pred").string() + " --output " + (d / "out/scores.json").string());
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_NE(r.output.find("traffic-sign"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("frames scored  3 of 3"), std::string::npos) << r.output;
    EXPECT_TRUE(fs::exists(d / "out/scores.json"));
    ASSERT_TRUE(fs::exists(d / "out/scores.txt"));
    OCCNL_NEEDS(test::HavePythonOracle(), "/usr/bin/python3 with numpy and PyYAML");
    fs::create_directories(d / "oracle");
    ASSERT_EQ(test::RunPython(test::OracleScript() + " " + OCCNL_BUILD_DATA_DIR_FOR_TESTS +
                              "/semantic-kitti.yaml " + (d / "kitti").string() + " " +
                              (d / "pred").string() + " 08 " + (d / "oracle").string()),
              0);
    EXPECT_EQ(test::ReadRaw(d / "out/scores.txt"), test::ReadRaw(d / "oracle/scores.txt"));
}

TEST(EvalTool, BrokenSubmissionListsProblemsAndExitsOne) {
    test::TempDir d;
    test::WriteEvalSequence(d / "kitti", d / "pred", "08", {0, 5, 10}, 4);
    fs::remove(test::PredDir(d / "pred", "08") / "000005.label");
    const std::string args = "eval --dataset " + (d / "kitti").string() + " --predictions " +
                             (d / "pred").string() + " --output " + (d / "out").string() + "/";
    const test::RunResult r = test::RunTool(args);
    EXPECT_EQ(r.code, 1) << r.output;
    EXPECT_NE(r.output.find("occnl: problem: 08/predictions/000005.label: missing"),
              std::string::npos)
        << r.output;
    EXPECT_NE(r.output.find("occnl: error: submission "), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(d / "out/scores.txt"));  // nothing half-done
    const test::RunResult partial = test::RunTool(args + " --allow-partial");
    EXPECT_EQ(partial.code, 0) << partial.output;
    EXPECT_NE(partial.output.find("skipped 08/predictions/000005.label: missing"),
              std::string::npos)
        << partial.output;
    EXPECT_NE(partial.output.find("frames scored  2 of 3"), std::string::npos) << partial.output;
    EXPECT_TRUE(fs::exists(d / "out/scores.json"));
}

}  // namespace
}  // namespace occ
