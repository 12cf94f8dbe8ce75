// End-to-end checks of the `occnl` program: exit codes and one-line errors.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include "TinySequence.hpp"
#include "ToolRunner.hpp"

namespace occ {
namespace {

using test::RunResult;
using test::RunTool;
namespace fs = std::filesystem;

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

// The calib.txt of KITTI's image archives has P0-P3 and no Tr: a user who unpacked image_2 over
// SemanticKITTI's sequence gets told which calib.txt has it, and which file is wrong.
TEST(Tool, ACalibWithoutTrSaysWhichCalibHasIt) {
    test::TempDir root;
    test::WriteTinySequence(root / "08", 6, 5);
    test::WriteText(root / "08/calib.txt",
                    "P0: 7.188560e+02 0 6.071928e+02 0 0 7.188560e+02 1.852157e+02 0 0 0 1 0\n"
                    "P2: 7.188560e+02 0 6.071928e+02 4.538225e+01 0 7.188560e+02 1.852157e+02 "
                    "-1.130887e-01 0 0 1 3.779761e-03\n");
    const RunResult r = RunTool("info " + (root / "08").string());
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.output.find("occnl: error: "), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("08/calib.txt"), std::string::npos) << r.output;
    for (const char* part :
         {"no 'Tr:' line", "image archives (data_odometry_color / _gray) has none",
          "SemanticKITTI's calib.txt", "data_odometry_calib.zip"})
        EXPECT_NE(r.output.find(part), std::string::npos) << part << "\n" << r.output;
}

// #33 case 17: a FIFO in place of a scan blocked every reader forever, and a file linked to a
// device was read without end. `timeout` turns a regression into a failure instead of a hang.
TEST(Tool, AFifoOrADeviceInPlaceOfAFileIsRefusedAtOnce) {
    test::TempDir root;
    test::WriteTinySequence(root / "08", 6, 5);
    const std::string seq = (root / "08").string();
    const auto run = [](const std::string& args) {
        return test::RunProgram("timeout 60 " + std::string(OCCNL_TOOL_PATH), args);
    };
    ASSERT_EQ(run("voxelize " + seq + " " + (root / "vox").string()).code, 0);
    const fs::path scan = root / "08/velodyne/000002.bin";
    fs::remove(scan);
    ASSERT_EQ(::mkfifo(scan.c_str(), 0644), 0);
    for (const std::string& args :
         {"info " + seq + " --check", "voxelize " + seq + " " + (root / "vox2").string()}) {
        const RunResult r = run(args);
        EXPECT_EQ(r.code, 1) << args << "\n" << r.output;
        EXPECT_NE(r.output.find("08/velodyne/000002.bin: not a regular file (a FIFO; refused)"),
                  std::string::npos)
            << args << "\n"
            << r.output;
    }
    EXPECT_FALSE(fs::exists(root / "vox2"));
    const fs::path label = root / "08/labels/000000.label";
    fs::remove(label);
    fs::create_symlink("/dev/zero", label);
    const RunResult r =
        run("refine " + (root / "vox").string() + " " + seq + " " + (root / "refined").string());
    EXPECT_EQ(r.code, 1) << r.output;
    EXPECT_NE(r.output.find("08/labels/000000.label: not a regular file (a device; refused)"),
              std::string::npos)
        << r.output;
    EXPECT_FALSE(fs::exists(root / "refined"));
}

}  // namespace
}  // namespace occ
