// The output rules (io/OutputDir): one temporary pattern, inputs never written, staged outputs
// that appear whole or not at all, and --force that replaces only a command's own output.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>

#include "TestUtil.hpp"
#include "occ/io/Files.hpp"
#include "occ/io/OutputDir.hpp"

namespace occ::io {
namespace {

namespace fs = std::filesystem;

// A temporary name of a process that cannot exist (beyond Linux's pid_max), on this host.
fs::path DeadTemp(const fs::path& final_path) {
    const std::string t = TempPathFor(final_path).string();
    return t.substr(0, t.rfind('.') + 1) + "999999999";
}

TEST(TempNames, OnePatternThatParsesBack) {
    const fs::path t = TempPathFor("/data/out/000010.label");
    EXPECT_EQ(t.parent_path(), fs::path("/data/out"));
    const std::optional<TempOwner> owner = ParseTempName(t.filename().string());
    ASSERT_TRUE(owner.has_value());
    EXPECT_EQ(owner->pid, static_cast<long>(::getpid()));
    EXPECT_EQ(owner->final_name, "000010.label");
    EXPECT_TRUE(owner->Running());
    // A directory given with a trailing slash names the directory.
    EXPECT_EQ(TempPathFor("/data/out/").parent_path(), fs::path("/data"));
    // Names a user may have: never taken for ours.
    for (const char* name : {"results.tmp.123", "a.occnl-tmp.", "a.occnl-tmp.host",
                             "x.occnl-tmp.h.12a", ".occnl-tmp.h.1", "notes.txt"})
        EXPECT_FALSE(ParseTempName(name).has_value()) << name;
}

TEST(TempNames, OnlyStaleOnesOfOurPatternAreRemoved) {
    test::TempDir d;
    test::WriteText(d / "results.tmp.123", "a user's file");
    test::WriteText(d / "000010.label", "a frame");
    test::WriteText(DeadTemp(d / "000010.label"), "left by a killed run");
    test::WriteText(TempPathFor(d / "000015.label"), "this process's own, still running");
    fs::create_directories(DeadTemp(d / "out"));
    test::WriteText(DeadTemp(d / "out") / "000000.bin", "staged");
    EXPECT_EQ(RemoveStaleTemps(d.path(), "out"), 1);  // only the one for "out"
    EXPECT_FALSE(fs::exists(DeadTemp(d / "out")));
    EXPECT_TRUE(fs::exists(DeadTemp(d / "000010.label")));
    EXPECT_EQ(RemoveStaleTemps(d.path()), 1);
    EXPECT_FALSE(fs::exists(DeadTemp(d / "000010.label")));
    EXPECT_TRUE(fs::exists(d / "results.tmp.123"));
    EXPECT_TRUE(fs::exists(d / "000010.label"));
    EXPECT_TRUE(fs::exists(TempPathFor(d / "000015.label")));
}

std::string OverlapError(const fs::path& out, const fs::path& input) {
    return test::ErrorOf([&] { CheckOutsideInputs(out, {input}); });
}

TEST(CheckOutsideInputs, RefusesTheInputItsInsideAndWhatContainsIt) {
    test::TempDir d;
    fs::create_directories(d / "kitti/sequences/08/velodyne");
    fs::create_symlink(d / "kitti", d / "link");
    const fs::path seq = d / "kitti/sequences/08";
    EXPECT_NE(OverlapError(seq, seq).find("08: is the input"), std::string::npos);
    EXPECT_NE(OverlapError(seq / "velodyne", seq).find("is inside the input"), std::string::npos);
    EXPECT_NE(OverlapError(seq / "new", seq).find("is inside the input"), std::string::npos);
    EXPECT_NE(OverlapError(d / "kitti", seq).find("contains the input"), std::string::npos);
    // Through a link and "..": the same directory.
    EXPECT_NE(OverlapError(d / "link/sequences/08/voxels", seq).find("is inside the input"),
              std::string::npos);
    EXPECT_NE(OverlapError(d / "kitti/sequences/00/../08", seq).find("is the input"),
              std::string::npos);
    // A sibling whose name starts like the input is outside it.
    EXPECT_EQ(OverlapError(d / "kitti/sequences/08-voxels", seq), "");
}

TEST(StagedOutput, AppearsWholeOrNotAtAll) {
    test::TempDir d;
    {
        StagedOutput out(d / "v", VoxelizeOutput(), {}, false);
        WriteAtomic(out.Dir() / "000000.label", std::string("x"));
        EXPECT_FALSE(fs::exists(d / "v"));  // nothing visible before the commit
        WriteAtomic(out.Dir() / "voxelize.json", std::string("{}"));
        out.Commit();
    }
    EXPECT_TRUE(fs::exists(d / "v/000000.label"));
    {  // an error before the commit: the staging directory goes, OUT is as it was
        StagedOutput out(d / "w", VoxelizeOutput(), {}, false);
        WriteAtomic(out.Dir() / "000000.label", std::string("x"));
    }
    EXPECT_FALSE(fs::exists(d / "w"));
    int entries = 0;
    for (const auto& e : fs::directory_iterator(d.path())) entries += e.exists() ? 1 : 0;
    EXPECT_EQ(entries, 1);  // v only: no staging directory is left
    // No record, no commit.
    StagedOutput bad(d / "x", VoxelizeOutput(), {}, false);
    EXPECT_NE(test::ErrorOf([&] { bad.Commit(); }).find("wrote no voxelize.json"),
              std::string::npos);
}

TEST(StagedOutput, ForceReplacesOnlyTheSameCommandsOwnOutput) {
    test::TempDir d;
    const auto make = [&](const std::string& content, bool force) {
        StagedOutput out(d / "v", VoxelizeOutput(), {}, force);
        WriteAtomic(out.Dir() / "000000.label", content);
        WriteAtomic(out.Dir() / "voxelize.json", std::string("{}"));
        out.Commit();
    };
    make("first", false);
    EXPECT_NE(test::ErrorOf([&] { make("second", false); }).find("--force replaces it"),
              std::string::npos);
    make("second", true);
    EXPECT_EQ(ReadText(d / "v/000000.label"), "second");
    // Another command's output, or a user's file inside: refused even with --force.
    EXPECT_NE(test::ErrorOf([&] {
                  StagedOutput(d / "v", RefineOutput(), {}, true);
              }).find("holds the output of occnl voxelize"),
              std::string::npos);
    test::WriteText(d / "v/notes.txt", "mine");
    EXPECT_NE(test::ErrorOf([&] {
                  make("third", true);
              }).find("v/notes.txt: not written by occnl voxelize"),
              std::string::npos);
    EXPECT_EQ(ReadText(d / "v/notes.txt"), "mine");
    EXPECT_EQ(ReadText(d / "v/000000.label"), "second");
    // A directory no command wrote.
    fs::create_directories(d / "user");
    test::WriteText(d / "user/a.txt", "a");
    EXPECT_NE(test::ErrorOf([&] {
                  StagedOutput(d / "user", VoxelizeOutput(), {}, true);
              }).find("not empty and not written by occnl voxelize"),
              std::string::npos);
}

// #33, WEAK: with a parent that takes no new entry the error named the staging directory, and an
// earlier output that could not be removed whole stayed beside OUT as a silent temporary. An
// immutable directory (chattr +i, root only) stands for both.
TEST(StagedOutput, AParentThatTakesNothingIsOutsErrorAndWhatCannotGoIsNamed) {
    test::TempDir d;
    fs::create_directories(d / "locked");
    const bool can_lock =
        std::system(("chattr +i " + (d / "locked").string() + " 2>/dev/null").c_str()) == 0;
    OCCNL_NEEDS(can_lock, "chattr +i needs root on ext4, xfs or btrfs");
    const std::string error =
        test::ErrorOf([&] { StagedOutput(d / "locked/v", VoxelizeOutput(), {}, false); });
    std::system(("chattr -i " + (d / "locked").string()).c_str());
    EXPECT_EQ(error, (d / "locked/v").string() + ": cannot create (Operation not permitted)");
    EXPECT_TRUE(fs::is_empty(d / "locked"));
    // An earlier output with an immutable file, replaced with --force.
    const auto make = [&](const std::string& content) {
        StagedOutput out(d / "v", VoxelizeOutput(), {}, true);
        WriteAtomic(out.Dir() / "000000.label", content);
        WriteAtomic(out.Dir() / "voxelize.json", std::string("{}"));
        out.Commit();
    };
    make("first");
    std::system(("chattr +i " + (d / "v/000000.label").string()).c_str());
    ::testing::internal::CaptureStderr();
    make("second");
    const std::string warning = ::testing::internal::GetCapturedStderr();
    EXPECT_EQ(ReadText(d / "v/000000.label"), "second");
    fs::path left;
    for (const auto& e : fs::directory_iterator(d.path()))
        if (ParseTempName(e.path().filename().string())) left = e.path();
    ASSERT_FALSE(left.empty()) << "the earlier output could not go: it is there";
    EXPECT_NE(warning.find("occnl voxelize: warning: " + (d / "v").string() +
                           " is in place; its earlier version could not be removed ("),
              std::string::npos)
        << warning;
    EXPECT_NE(warning.find("is left in " + left.string()), std::string::npos) << warning;
    std::system(("chattr -i " + (left / "000000.label").string()).c_str());
}

}  // namespace
}  // namespace occ::io
