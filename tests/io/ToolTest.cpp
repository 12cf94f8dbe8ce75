// End-to-end checks of the `occnl` program: exit codes and one-line errors.
#include <gtest/gtest.h>

#include "TinySequence.hpp"
#include "ToolRunner.hpp"

namespace occ {
namespace {

using test::RunResult;
using test::RunTool;

TEST(Tool, VersionNamesTheCommit) {
    const RunResult r = RunTool("--version");
    EXPECT_EQ(r.code, 0);
    EXPECT_EQ(r.output.rfind("occnl 0.", 0), 0u) << r.output;
    EXPECT_NE(r.output.find("(commit "), std::string::npos) << r.output;
}

TEST(Tool, UsageErrorsExitTwo) {
    EXPECT_EQ(RunTool("").code, 2);
    EXPECT_EQ(RunTool("no-such-command").code, 2);
    EXPECT_EQ(RunTool("info").code, 2);  // missing SEQUENCE_DIR
}

TEST(Tool, InfoCheckOnAValidSequence) {
    test::TempDir root;
    test::WriteTinySequence(root / "08", 6, 5);
    const RunResult r = RunTool("info " + (root / "08").string() + " --check");
    EXPECT_EQ(r.code, 0) << r.output;
    EXPECT_NE(r.output.find("scans         6"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("voxel frames  2"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("moving-car"), std::string::npos) << r.output;
}

TEST(Tool, BadInputIsOneLineAndExitsOne) {
    test::TempDir root;
    test::WriteTinySequence(root / "08", 6, 5);
    io::WritePointLabels(root / "08/labels/000002.label", {40, 40, 40, 40, 1234});
    const RunResult r = RunTool("info " + (root / "08").string() + " --check");
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(
        r.output.find("occnl: error: 08/labels: 1 semantic id not in the class table: 1234 (1 "
                      "point, first 08/labels/000002.label #4)"),
        std::string::npos)
        << r.output;
}

}  // namespace
}  // namespace occ
