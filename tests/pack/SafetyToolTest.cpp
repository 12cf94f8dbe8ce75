// A user's data is never lost (issue #13), through the `occnl` command line: every case either
// leaves the user's bytes as they were (hashed before and after) or is refused with a non-zero
// exit and a message naming the problem. Kill tests stop a command at each rename of its output
// (strace -e inject=...:signal=SIGKILL:when=N), then read and resume what is left.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <map>
#include <sstream>

#include "PackFixture.hpp"
#include "ToolRunner.hpp"
#include "occ/core/Sha256.hpp"
#include "occ/io/Files.hpp"
#include "occ/io/OutputDir.hpp"

namespace occ::pack {
namespace {

namespace fs = std::filesystem;
using test::RunResult;
using test::RunTool;

// Relative path -> SHA-256 of every file (and "DIR/" for every directory) under `dir`.
std::map<std::string, std::string> Hashes(const fs::path& dir) {
    std::map<std::string, std::string> out;
    for (const fs::directory_entry& e : fs::recursive_directory_iterator(dir)) {
        const std::string rel = fs::relative(e.path(), dir).generic_string();
        if (e.is_directory()) {
            out[rel + "/"] = "";
        } else {
            const std::vector<std::uint8_t> b = test::ReadRaw(e.path());
            out[rel] = Sha256::Hex(b.data(), b.size());
        }
    }
    return out;
}

// A user's copy of the small synthetic dataset (sequences 00 and 08 with voxels/), and a work
// directory beside it.
class Safety : public ::testing::Test {
  protected:
    void SetUp() override {
        fs::copy(test::PackData::Get().Root(), Kitti(), fs::copy_options::recursive);
        before_ = Hashes(Kitti());
    }
    fs::path Kitti() const { return dir_ / "kitti"; }
    fs::path Seq(const std::string& s = "08") const { return Kitti() / "sequences" / s; }
    fs::path Work(const std::string& name) const { return dir_ / name; }
    std::string S(const fs::path& p) const { return p.string(); }
    // The dataset is byte for byte as it was.
    void ExpectDatasetUntouched() const { EXPECT_EQ(Hashes(Kitti()), before_); }
    static void ExpectRefused(const RunResult& r, const std::string& message) {
        EXPECT_NE(r.code, 0) << r.output;
        EXPECT_NE(r.output.find(message), std::string::npos) << r.output;
        EXPECT_EQ(r.output.find("occnl-tmp"), std::string::npos)
            << "names a temporary: " << r.output;
    }

    test::TempDir dir_;
    std::map<std::string, std::string> before_;
};

TEST_F(Safety, OutputsThatAreInputsAreRefused) {
    // voxelize SEQ SEQ/velodyne would replace the raw scans.
    ExpectRefused(RunTool("voxelize " + S(Seq()) + " " + S(Seq() / "velodyne") + " --frames 0:0"),
                  "velodyne: is inside the input");
    // refine V SEQ V and noise V V would overwrite the clean labels.
    const fs::path v = Seq() / "voxels";
    ExpectRefused(RunTool("refine " + S(v) + " " + S(Seq()) + " " + S(v)), "voxels: is the input");
    ExpectRefused(RunTool("noise " + S(v) + " " + S(v) + " --sequence 08"), "voxels: is the input");
    // pack build K K writes a pack into the dataset; K/sub is inside it.
    const std::string recipe = test::RecipeFile(dir_.path());
    ExpectRefused(RunTool("pack build " + S(Kitti()) + " " + S(Kitti()) + " --recipe " + recipe),
                  "is the input");
    ExpectRefused(
        RunTool("pack build " + S(Kitti()) + " " + S(Kitti() / "packs") + " --recipe " + recipe),
        "is inside the input");
    // An output that contains the input.
    ExpectRefused(RunTool("voxelize " + S(Seq()) + " " + S(Kitti() / "sequences")),
                  "contains the input");
    ExpectDatasetUntouched();
}

TEST_F(Safety, ForeignOrEarlierOutputsAreNotReplacedWithoutForce) {
    // A directory of the user's, with a file named like an old temporary.
    fs::create_directories(Work("mine"));
    test::WriteText(Work("mine/results.tmp.123"), "user data");
    const std::string recipe = test::RecipeFile(dir_.path());
    ExpectRefused(RunTool("pack build " + S(Kitti()) + " " + S(Work("mine")) + " --recipe " +
                          recipe + " --variants refined"),
                  "not empty and not written by occnl pack build");
    ExpectRefused(RunTool("voxelize " + S(Seq()) + " " + S(Work("mine")) + " --frames 0:0"),
                  "not empty and not written by occnl voxelize");
    ExpectRefused(RunTool("voxelize " + S(Seq()) + " " + S(Work("mine")) + " --frames 0:0 --force"),
                  "not empty and not written by occnl voxelize");
    EXPECT_EQ(io::ReadText(Work("mine/results.tmp.123")), "user data");
    // pack export into the dataset would replace its own voxels/.
    ASSERT_EQ(RunTool("pack build " + S(Kitti()) + " " + S(Work("pack")) + " --recipe " + recipe +
                      " --variants refined")
                  .code,
              0);
    ExpectRefused(
        RunTool("pack export " + S(Work("pack")) + " " + S(Kitti())),
        "voxels: holds the output of occnl voxelize (voxelize.json), not of occnl pack export");
    // Its own earlier output: refused, then replaced with --force.
    const std::string exp =
        "pack export " + S(Work("pack")) + " " + S(Work("e")) + " --dataset " + S(Kitti());
    ASSERT_EQ(RunTool(exp).code, 0);
    ExpectRefused(RunTool(exp), "holds earlier output of occnl pack export; --force replaces it");
    const RunResult forced = RunTool(exp + " --force");
    EXPECT_EQ(forced.code, 0) << forced.output;
    // voxelize, refine and noise alike; --force never replaces another command's output.
    const std::string vox = "voxelize " + S(Seq()) + " " + S(Work("v")) + " --frames 0:5";
    ASSERT_EQ(RunTool(vox).code, 0);
    ExpectRefused(RunTool(vox), "holds earlier output of occnl voxelize");
    EXPECT_EQ(RunTool(vox + " --force").code, 0);
    ExpectRefused(
        RunTool("refine " + S(Seq() / "voxels") + " " + S(Seq()) + " " + S(Work("v")) + " --force"),
        "holds the output of occnl voxelize (voxelize.json), not of occnl refine");
    // A file of the user's put into an output: --force refuses to replace the directory.
    test::WriteText(Work("v/notes.txt"), "mine");
    ExpectRefused(RunTool(vox + " --force"), "v/notes.txt: not written by occnl voxelize");
    EXPECT_EQ(io::ReadText(Work("v/notes.txt")), "mine");
    // synth --force replaces a synthetic sequence, never a dataset's sequence.
    ExpectRefused(RunTool("synth " + S(Kitti()) + " --sequence 08 --preset tiny --scans 3 --force"),
                  "08/voxels: not written by occnl synth");
    ExpectDatasetUntouched();
}

TEST_F(Safety, ChecksBeforeWritingRefuseMismatchedOrMissingInputs) {
    const fs::path v = Seq() / "voxels";
    // refine without the sequence's point labels would remove every moving voxel.
    fs::copy(Seq(), Work("nolabels"), fs::copy_options::recursive);
    fs::remove_all(Work("nolabels/labels"));
    fs::remove_all(Work("nolabels/voxels"));
    ExpectRefused(RunTool("refine " + S(v) + " " + S(Work("nolabels")) + " " + S(Work("r"))),
                  "labels: missing");
    EXPECT_FALSE(fs::exists(Work("r")));
    // Voxels of 08 with the scans of 00.
    ExpectRefused(RunTool("refine " + S(v) + " " + S(Seq("00")) + " " + S(Work("r"))),
                  "voxels: made from another sequence (21 scans, poses.txt sha256 ");
    EXPECT_FALSE(fs::exists(Work("r")));
    // The dataset's voxels/ of another sequence (no record): named by the directory they sit in.
    fs::copy(Kitti(), Work("bare"), fs::copy_options::recursive);
    fs::remove(Work("bare/sequences/08/voxels/voxelize.json"));
    ExpectRefused(RunTool("refine " + S(Work("bare/sequences/08/voxels")) + " " +
                          S(Work("bare/sequences/00")) + " " + S(Work("r"))),
                  "belongs to the sequence");
    // #33 case 16: pack build (and info --check) took the voxels of 00 as the labels of 08.
    fs::copy(Kitti(), Work("swapped"), fs::copy_options::recursive);
    fs::remove_all(Work("swapped/sequences/08/voxels"));
    fs::copy(Seq("00") / "voxels", Work("swapped/sequences/08/voxels"),
             fs::copy_options::recursive);
    ExpectRefused(RunTool("pack build " + S(Work("swapped")) + " " + S(Work("p")) + " --recipe " +
                          test::RecipeFile(dir_.path()) + " --variants refined"),
                  "08/voxels: made from another sequence (");
    EXPECT_FALSE(fs::exists(Work("p")));
    ExpectRefused(RunTool("info " + S(Work("swapped/sequences/08")) + " --check"),
                  "08/voxels: made from another sequence (");
    // A refine that fails half-way (frame 10's .invalid is cut short) leaves nothing, so noise
    // cannot run "on 1 frames".
    fs::copy(Seq(), Work("half"), fs::copy_options::recursive);
    std::vector<std::uint8_t> cut = test::ReadRaw(Work("half/voxels/000010.invalid"));
    cut.resize(cut.size() / 2);
    test::WriteRaw(Work("half/voxels/000010.invalid"), cut);
    ExpectRefused(
        RunTool("refine " + S(Work("half/voxels")) + " " + S(Work("half")) + " " + S(Work("r"))),
        "000010.invalid");
    EXPECT_FALSE(fs::exists(Work("r")));
    ExpectRefused(RunTool("noise " + S(Work("r")) + " " + S(Work("n")) + " --sequence 08"),
                  "r: not a directory");
    // A directory changed after its command wrote it: a frame removed from a refine output.
    ASSERT_EQ(RunTool("refine " + S(v) + " " + S(Seq()) + " " + S(Work("r2"))).code, 0);
    for (const char* ext : {".bin", ".label", ".invalid", ".occluded"})
        fs::remove(Work("r2") / ("000005" + std::string(ext)));
    ExpectRefused(
        RunTool("noise " + S(Work("r2")) + " " + S(Work("n")) + " --sequence 08"),
        "refine.json: lists 5 frames but the directory holds 4 (frame 000005 is missing)");
    ExpectDatasetUntouched();
}

TEST_F(Safety, DataSanityIsCheckedWhereverItIsRead) {
    // A pose with a doubled rotation passed `info --check` and voxelized.
    fs::copy(Seq(), Work("seq"), fs::copy_options::recursive);
    fs::remove_all(Work("seq/voxels"));
    std::string poses = io::ReadText(Work("seq/poses.txt"));
    const auto second = poses.find('\n') + 1;
    const auto end = poses.find('\n', second);
    std::istringstream in(poses.substr(second, end - second));
    std::string line;
    for (int i = 0; i < 12; ++i) {
        double x = 0;
        in >> x;
        const bool rotation = i % 4 != 3;
        char buf[40];
        std::snprintf(buf, sizeof buf, "%s%.9e", i == 0 ? "" : " ", rotation ? 2 * x : x);
        line += buf;
    }
    poses.replace(second, end - second, line);
    test::WriteText(Work("seq/poses.txt"), poses);
    ExpectRefused(RunTool("info " + S(Work("seq")) + " --check"),
                  "poses.txt line 2: the rotation is not orthonormal");
    ExpectRefused(RunTool("voxelize " + S(Work("seq")) + " " + S(Work("v"))),
                  "poses.txt line 2: the rotation is not orthonormal");
    EXPECT_FALSE(fs::exists(Work("v")));
    // info --check reads voxels/: a wrong size and a missing companion are named.
    fs::copy(Seq(), Work("seq2"), fs::copy_options::recursive);
    std::vector<std::uint8_t> bin = test::ReadRaw(Work("seq2/voxels/000005.bin"));
    bin.pop_back();
    test::WriteRaw(Work("seq2/voxels/000005.bin"), bin);
    ExpectRefused(RunTool("info " + S(Work("seq2")) + " --check"),
                  "seq2/voxels/000005.bin: 32767 bytes, expected 32768");
    fs::remove(Work("seq2/voxels/000005.bin"));
    ExpectRefused(RunTool("info " + S(Work("seq2")) + " --check"),
                  "seq2/voxels/000005.bin: cannot open");
    ExpectDatasetUntouched();
}

TEST_F(Safety, UsageErrorsExitTwo) {
    const std::string seq = S(Seq()), v = S(Seq() / "voxels");
    for (const std::string& args :
         {"voxelize " + seq + " " + S(Work("v")) + " --threads -1",
          "voxelize " + seq + " " + S(Work("v")) + " --past -3",
          "voxelize " + seq + " " + S(Work("v")) + " --frames 9:2",
          "synth " + S(Work("k")) + " --scans 0", "synth " + S(Work("k")) + " --threads -2",
          "refine " + v + " " + seq + " " + S(Work("r")) + " --margin -1",
          "refine " + v + " " + seq + " " + S(Work("r")) + " --mask-scans -1",
          "refine " + v + " " + seq + " " + S(Work("r")) + " --fill 7",
          "noise " + v + " " + S(Work("n")) + " --rate -0.1",
          "noise " + v + " " + S(Work("n")) + " --rate 1.5",
          "pack verify " + S(Work("p")) + " --threads -1",
          "pack build " + S(Kitti()) + " " + S(Work("p")) + " --shard 3/2",
          "pack build " + S(Kitti()) + " " + S(Work("p")) + " --threads -4",
          "render " + v + " --frame -1 --bev " + S(Work("b.png")),
          "render " + v + " --scale 0 --bev " + S(Work("b.png")),
          "eval --dataset " + S(Kitti()) + " --predictions " + S(Work("x")) + " --threads -1",
          // Checked after parsing (#33, WEAK: these exited 1).
          "noise " + S(Work("vv")) + " " + S(Work("n")) + " --rate 0.5"}) {
        if (args.find("vv") != std::string::npos)
            fs::copy(Seq() / "voxels", Work("vv"), fs::copy_options::recursive);
        const RunResult r = RunTool(args);
        EXPECT_EQ(r.code, 2) << args << "\n" << r.output;
    }
    for (const char* name : {"v", "k", "r", "n", "p", "b.png"})
        EXPECT_FALSE(fs::exists(Work(name))) << name;
    ExpectDatasetUntouched();
}

TEST_F(Safety, APackFrameSwappedFromAnotherVariantIsNotReused) {
    const std::string build = "pack build " + S(Kitti()) + " " + S(Work("pack")) + " --recipe " +
                              test::RecipeFile(dir_.path()) + " --variants asym-50,asym-90";
    ASSERT_EQ(RunTool(build).code, 0);
    // The user "repairs" a frame with another variant's file: the header is valid, the bytes are
    // not those the build wrote.
    fs::copy_file(Work("pack/asym-90/00/000010.occ"), Work("pack/asym-50/00/000010.occ"),
                  fs::copy_options::overwrite_existing);
    ExpectRefused(RunTool(build), "asym-50/00/000010.occ: not the bytes this build wrote there");
    // A frame file without its journal line (a build killed between the two) is built again.
    fs::copy_file(Work("pack/asym-90/00/000010.occ"), Work("pack/asym-50/00/000010.occ"),
                  fs::copy_options::overwrite_existing);
    for (const fs::directory_entry& e : fs::directory_iterator(Work("pack/journal"))) {
        std::string text = io::ReadText(e.path()), kept;
        std::istringstream lines(text);
        for (std::string l; std::getline(lines, l);) {
            if (l.rfind("asym-50/00/000010.occ ", 0) != 0) kept += l + "\n";
        }
        test::WriteText(e.path(), kept);
    }
    const RunResult again = RunTool(build);
    EXPECT_EQ(again.code, 0) << again.output;
    EXPECT_EQ(RunTool("pack verify " + S(Work("pack"))).code, 0);
    // A class table other than the pack's is an error where the pack is read.
    std::string table =
        io::ReadText(std::string(OCCNL_BUILD_DATA_DIR_FOR_TESTS) + "/semantic-kitti.yaml");
    table += "\n# a user's edit\n";
    test::WriteText(Work("classes.yaml"), table);
    ExpectRefused(RunTool("pack info " + S(Work("pack")) + " --classes " + S(Work("classes.yaml"))),
                  "built with class table");
    ExpectRefused(RunTool("pack export " + S(Work("pack")) + " " + S(Work("e")) + " --classes " +
                          S(Work("classes.yaml"))),
                  "built with class table");
    EXPECT_FALSE(fs::exists(Work("e")));
    ExpectDatasetUntouched();
}

// Runs `command` under strace, killed (SIGKILL) at its N-th rename. Returns the exit status.
int KillAtRename(const std::string& command, int n) {
    const std::string calls = "rename,renameat,renameat2";
    const std::string cmd = "strace -f -qq -o /dev/null -e trace=" + calls + " -e inject=" + calls +
                            ":signal=SIGKILL:when=" + std::to_string(n) + " " + command +
                            " > /dev/null 2>&1";
    return std::system(cmd.c_str());
}

TEST_F(Safety, AVoxelizeKilledAtAnyRenameLeavesNothingThatIsRead) {
    ASSERT_EQ(std::system("strace -V > /dev/null 2>&1"), 0)
        << "strace is needed (scripts/setup.sh)";
    const std::string tool = OCCNL_TOOL_PATH;
    const std::string args =
        " voxelize " + S(Seq()) + " " + S(Work("v")) + " --frames 0:5 --threads 1";
    ASSERT_EQ(RunTool(args + " --preset moderate").code, 0);  // the reference bytes
    const auto want = Hashes(Work("v"));
    fs::rename(Work("v"), Work("reference"));
    int killed = 0;
    // 2 frames x 4 files + voxelize.json, then the output's own rename: 10 renames.
    for (int n = 1; n <= 11; ++n) {
        const int status = KillAtRename(tool + args + " --preset moderate", n);
        const bool done = status == 0;
        killed += done ? 0 : 1;
        if (!done) {
            EXPECT_FALSE(fs::exists(Work("v")))
                << "rename " << n << ": a partial output is visible";
            ExpectRefused(RunTool("refine " + S(Work("v")) + " " + S(Seq()) + " " + S(Work("r"))),
                          "v: not a directory");
            // What it left is its staging directory, refused by every reader.
            for (const fs::directory_entry& e : fs::directory_iterator(dir_.path())) {
                if (!io::ParseTempName(e.path().filename().string())) continue;
                const RunResult r =
                    RunTool("noise " + S(e.path()) + " " + S(Work("n")) + " --sequence 08");
                EXPECT_NE(r.output.find("unfinished output of an interrupted occnl run"),
                          std::string::npos)
                    << r.output;
            }
        }
        // Run again: the whole output, the same bytes as an uninterrupted run, no staging left.
        if (!done) {
            ASSERT_EQ(RunTool(args + " --preset moderate").code, 0) << "after rename " << n;
        }
        EXPECT_EQ(Hashes(Work("v")), want) << "rename " << n;
        for (const fs::directory_entry& e : fs::directory_iterator(dir_.path()))
            EXPECT_FALSE(io::ParseTempName(e.path().filename().string())) << e.path();
        // --force over a mild output, killed: the earlier output stays whole.
        ASSERT_EQ(RunTool(args + " --preset mild --force").code, 0);
        const auto mild = Hashes(Work("v"));
        if (KillAtRename(tool + args + " --preset moderate --force", n) != 0) {
            EXPECT_EQ(Hashes(Work("v")), mild) << "rename " << n;
        } else {
            EXPECT_EQ(Hashes(Work("v")), want) << "rename " << n;
        }
        fs::remove_all(Work("v"));
    }
    EXPECT_EQ(killed, 10);
    ExpectDatasetUntouched();
}

TEST_F(Safety, APackBuildKilledAtAnyRenameResumesToTheSameBytes) {
    const std::string args = " pack build " + S(Kitti()) + " " + S(Work("p")) + " --recipe " +
                             test::RecipeFile(dir_.path()) + " --variants refined --threads 1";
    ASSERT_EQ(RunTool(args).code, 0);
    const auto want = test::Tree(Work("p"));
    fs::remove_all(Work("p"));
    // build.json, source-fingerprint.json, 10 frames, manifest.json: 13 renames.
    int killed = 0;
    for (int n = 1; n <= 14; ++n) {
        const bool done = KillAtRename(std::string(OCCNL_TOOL_PATH) + args, n) == 0;
        killed += done ? 0 : 1;
        if (!done) {
            // Until the manifest is written the pack is not a pack.
            EXPECT_NE(RunTool("pack verify " + S(Work("p"))).code, 0) << "rename " << n;
            const RunResult resumed = RunTool(args);
            ASSERT_EQ(resumed.code, 0) << "rename " << n << "\n" << resumed.output;
        }
        EXPECT_EQ(test::Tree(Work("p")), want) << "rename " << n;
        fs::remove_all(Work("p"));
    }
    EXPECT_EQ(killed, 13);
    ExpectDatasetUntouched();
}

// #33 case 13: --force over an earlier, verified pack deleted it right after the fingerprint, so a
// rebuild that failed or was killed (16 of 22 kill points) left neither pack. Now the new pack is
// built beside OUT and exchanged with it in one step: at every kill point OUT is the earlier pack
// whole, or the new one whole.
TEST_F(Safety, APackBuildForcedOverAnotherPackIsTheEarlierOrTheNewPackWhole) {
    const std::string recipe = test::RecipeFile(dir_.path());
    const auto build = [&](const fs::path& out, const std::string& variants) {
        return " pack build " + S(Kitti()) + " " + S(out) + " --recipe " + recipe +
               " --threads 1 --variants " + variants;
    };
    ASSERT_EQ(RunTool(build(Work("new"), "refined,asym-50")).code, 0);
    const auto want_new = test::Tree(Work("new"));
    ASSERT_EQ(RunTool(build(Work("old"), "refined")).code, 0);
    const auto want_old = test::Tree(Work("old"));
    const auto leftovers = [&] {
        int n = 0;
        for (const fs::directory_entry& e : fs::directory_iterator(dir_.path()))
            n += e.path().filename().string().find("occnl-rebuild") != std::string::npos;
        return n;
    };
    int killed = 0;
    for (int n = 1; n <= 60; ++n) {
        fs::remove_all(Work("p"));
        fs::copy(Work("old"), Work("p"), fs::copy_options::recursive);
        const std::string force = build(Work("p"), "refined,asym-50") + " --force";
        const bool done = KillAtRename(std::string(OCCNL_TOOL_PATH) + force, n) == 0;
        if (done) {
            EXPECT_EQ(test::Tree(Work("p")), want_new) << "uninterrupted";
            EXPECT_EQ(leftovers(), 0);
            break;
        }
        ++killed;
        const auto now = test::Tree(Work("p"));
        EXPECT_TRUE(now == want_old || now == want_new) << "rename " << n << ": neither pack whole";
        EXPECT_EQ(RunTool("pack verify " + S(Work("p"))).code, 0) << "rename " << n;
        // Run again: the new pack, whole, and nothing left beside it.
        const RunResult again = RunTool(force);
        ASSERT_EQ(again.code, 0) << "rename " << n << "\n" << again.output;
        EXPECT_EQ(test::Tree(Work("p")), want_new) << "rename " << n;
        EXPECT_EQ(leftovers(), 0) << "rename " << n;
    }
    EXPECT_GT(killed, 10);
    ExpectDatasetUntouched();
}

// #33 case 15: export --dataset with a missing DIR exited 0 having copied no .bin / .occluded, and
// with another dataset copied its .bin beside the pack's labels, skipping the frames it lacked.
TEST_F(Safety, ExportWithADatasetChecksItIsThePacksOwnAndHasEveryFrame) {
    ASSERT_EQ(RunTool("pack build " + S(Kitti()) + " " + S(Work("pack")) + " --recipe " +
                      test::RecipeFile(dir_.path()) + " --variants refined")
                  .code,
              0);
    const auto export_with = [&](const fs::path& dataset) {
        return RunTool("pack export " + S(Work("pack")) + " " + S(Work("e")) +
                       " --variant refined --sequences 08 --dataset " + S(dataset));
    };
    ExpectRefused(export_with(Work("nowhere")),
                  "nowhere: not a SemanticKITTI root (no sequences/)");
    fs::copy(Kitti(), Work("other"), fs::copy_options::recursive);
    fs::remove_all(Work("other/sequences/08"));
    fs::copy(Seq("00"), Work("other/sequences/08"), fs::copy_options::recursive);
    ExpectRefused(export_with(Work("other")), "not the sequence the pack was built from (");
    fs::copy(Kitti(), Work("holey"), fs::copy_options::recursive);
    fs::remove(Work("holey/sequences/08/voxels/000010.bin"));
    ExpectRefused(export_with(Work("holey")),
                  "08/voxels/000010.bin: missing (--dataset copies every exported frame's");
    EXPECT_FALSE(fs::exists(Work("e")));
    // The dataset itself: every frame's .bin and .occluded beside the pack's labels.
    const RunResult ok = export_with(Kitti());
    ASSERT_EQ(ok.code, 0) << ok.output;
    for (const int f : io::ListFrames(Seq() / "voxels", ".label"))
        for (const char* ext : {".bin", ".occluded"}) {
            const std::string name = io::FrameName(f) + ext;
            EXPECT_EQ(test::ReadRaw(Work("e/sequences/08/voxels") / name),
                      test::ReadRaw(Seq() / "voxels" / name))
                << name;
        }
    ExpectDatasetUntouched();
}

TEST_F(Safety, EvalListsLayoutAndValueProblemsTogether) {
    // A submission of sequence 08 from its own voxels: one frame missing, one with a value that is
    // not a class.
    fs::create_directories(Work("pred/sequences/08/predictions"));
    for (const int f : {0, 5, 10, 15, 20}) {
        const std::string name = io::FrameName(f) + ".label";
        if (f != 5)
            fs::copy_file(Seq() / "voxels" / name, Work("pred/sequences/08/predictions") / name);
    }
    std::vector<std::uint8_t> bad =
        test::ReadRaw(Work("pred/sequences/08/predictions/000010.label"));
    bad[0] = 0xff;
    bad[1] = 0x7f;  // raw id 32767
    test::WriteRaw(Work("pred/sequences/08/predictions/000010.label"), bad);
    const RunResult r = RunTool("eval --dataset " + S(Kitti()) + " --predictions " +
                                S(Work("pred")) + " --sequences 08 --labels voxels");
    EXPECT_NE(r.code, 0);
    EXPECT_NE(r.output.find("000005.label: missing"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("000010.label"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("2 problems"), std::string::npos) << r.output;
    ExpectDatasetUntouched();
}

}  // namespace
}  // namespace occ::pack
