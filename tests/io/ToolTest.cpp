// End-to-end checks of the `occnl` program: exit codes and one-line errors.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>

#include "TinySequence.hpp"

namespace occ {
namespace {

struct RunResult {
    int code = -1;
    std::string output;  // stdout and stderr together
};

RunResult RunTool(const std::string& args) {
    RunResult r;
    const std::string cmd = std::string(OCCNL_TOOL_PATH) + " " + args + " 2>&1";
    FILE* pipe = ::popen(cmd.c_str(), "r");
    if (pipe == nullptr) return r;
    std::array<char, 4096> buf{};
    while (std::fgets(buf.data(), static_cast<int>(buf.size()), pipe) != nullptr)
        r.output += buf.data();
    const int status = ::pclose(pipe);
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return r;
}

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
        r.output.find("occnl: error: 08/labels/000002.label: point 4 has unknown semantic id 1234"),
        std::string::npos)
        << r.output;
}

}  // namespace
}  // namespace occ
