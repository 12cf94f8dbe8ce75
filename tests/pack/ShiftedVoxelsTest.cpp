// The pre-2020-08 SemanticKITTI voxels (semantic-kitti-api #49, jbehley/voxelizer #4): the old
// writer put voxel n at index n + 1 of every file. The test makes such a release itself from the
// fixture's voxels (its own shift of the bytes below, not the library's) and checks that
// fusion::CheckVoxelRelease tells it apart, that `occnl info --check` names it, and that refine,
// pack build and eval --labels voxels refuse it (writing nothing) unless --allow-shifted-voxels.
#include <gtest/gtest.h>

#include "PackFixture.hpp"
#include "ToolRunner.hpp"
#include "occ/fusion/VoxelRelease.hpp"
#include "occ/io/Files.hpp"

namespace occ::fusion {
namespace {

namespace fs = std::filesystem;

// The old writer's loop, re-derived from its source: `counter` was incremented before each
// write, so file index n + 1 got voxel n; index 0 kept its initial 0 and the last voxel fell
// off the end.
std::vector<std::uint8_t> OldWriterBits(const std::vector<std::uint8_t>& packed) {
    const std::size_t n = packed.size() * 8;
    std::vector<int> bits(n, 0), out(n, 0);
    for (std::size_t i = 0; i < n; ++i) bits[i] = (packed[i / 8] >> (7 - i % 8)) & 1;
    for (std::size_t i = 0; i + 1 < n; ++i) out[i + 1] = bits[i];
    std::vector<std::uint8_t> repacked(packed.size(), 0);
    for (std::size_t i = 0; i < n; ++i)
        if (out[i] != 0)
            repacked[i / 8] = static_cast<std::uint8_t>(repacked[i / 8] | (0x80 >> (i % 8)));
    return repacked;
}

std::vector<std::uint8_t> OldWriterLabels(const std::vector<std::uint8_t>& bytes) {
    // One uint16 per voxel: voxel n's two bytes go to voxel n + 1's place.
    std::vector<std::uint8_t> out(bytes.size(), 0);
    for (std::size_t i = 0; i + 3 < bytes.size(); i += 2) {
        out[i + 2] = bytes[i];
        out[i + 3] = bytes[i + 1];
    }
    return out;
}

// A copy of the fixture's dataset whose voxels/ of `shifted` sequences (all frames, or only
// `only_frame`) are rewritten as the old writer made them.
fs::path ShiftedCopy(const test::TempDir& d, const std::vector<std::string>& shifted,
                     int only_frame = -1) {
    const fs::path root = d / "kitti";
    fs::copy(test::PackData::Get().Root(), root, fs::copy_options::recursive);
    for (const std::string& s : shifted) {
        const fs::path voxels = root / "sequences" / s / "voxels";
        for (const int f : io::ListFrames(voxels, ".label")) {
            if (only_frame >= 0 && f != only_frame) continue;
            const std::string name = io::FrameName(f);
            for (const char* ext : {".bin", ".invalid", ".occluded"})
                test::WriteRaw(voxels / (name + ext),
                               OldWriterBits(test::ReadRaw(voxels / (name + ext))));
            test::WriteRaw(voxels / (name + ".label"),
                           OldWriterLabels(test::ReadRaw(voxels / (name + ".label"))));
        }
    }
    return root;
}

TEST(VoxelRelease, TellsTheCurrentFromTheShiftedRelease) {
    const fs::path seq_dir = test::PackData::Get().Root() / "sequences/00";
    const io::KittiSequence seq = io::KittiSequence::Open(seq_dir);
    const ReleaseCheck current = CheckVoxelRelease(seq, seq_dir / "voxels");
    EXPECT_EQ(current.release, VoxelRelease::kCurrent) << current.Describe(seq_dir / "voxels");
    ASSERT_EQ(current.frames.size(), 3u);  // the first, the last and one between
    EXPECT_EQ(current.frames.front().frame, 0);
    EXPECT_EQ(current.frames.back().frame, io::ListFrames(seq_dir / "voxels", ".bin").back());
    for (const FrameRelease& f : current.frames) {
        EXPECT_GT(f.occupied, 100);
        EXPECT_EQ(f.differ, 0);
        EXPECT_GT(f.differ_shifted, f.occupied / 10);  // a shift changes the ends of every run
    }

    test::TempDir d;
    const fs::path root = ShiftedCopy(d, {"00"});
    const io::KittiSequence old_seq = io::KittiSequence::Open(root / "sequences/00");
    const ReleaseCheck shifted = CheckVoxelRelease(old_seq, root / "sequences/00/voxels");
    EXPECT_EQ(shifted.release, VoxelRelease::kShifted);
    for (const FrameRelease& f : shifted.frames) EXPECT_EQ(f.differ_shifted, 0) << f.frame;
    EXPECT_NE(shifted.Describe(root / "sequences/00/voxels")
                  .find("the pre-2020-08 SemanticKITTI voxels (shifted up one voxel; "
                        "semantic-kitti-api #49)"),
              std::string::npos);

    // One frame shifted, the others not: a folder of two releases.
    test::TempDir m;
    const fs::path mixed = ShiftedCopy(m, {"00"}, 0);
    EXPECT_EQ(CheckVoxelRelease(io::KittiSequence::Open(mixed / "sequences/00"),
                                mixed / "sequences/00/voxels")
                  .release,
              VoxelRelease::kMixed);
    // Another sequence's .bin files are neither.
    test::TempDir o;
    const fs::path other = o / "kitti";
    fs::copy(test::PackData::Get().Root(), other, fs::copy_options::recursive);
    for (const int f : io::ListFrames(other / "sequences/00/voxels", ".bin")) {
        const std::string bin = io::FrameName(f) + ".bin";
        fs::copy_file(other / "sequences/08/voxels" / bin, other / "sequences/00/voxels" / bin,
                      fs::copy_options::overwrite_existing);
    }
    EXPECT_EQ(CheckVoxelRelease(io::KittiSequence::Open(other / "sequences/00"),
                                other / "sequences/00/voxels")
                  .release,
              VoxelRelease::kUnmatched);
}

TEST(VoxelRelease, CommandsThatReadVoxelsRefuseTheShiftedRelease) {
    test::TempDir d;
    const fs::path root = ShiftedCopy(d, {"00", "08"});
    const std::string r = root.string(), seq = (root / "sequences/00").string();
    const std::string why =
        "the pre-2020-08 SemanticKITTI voxels (shifted up one voxel; semantic-kitti-api #49)";

    const test::RunResult info = test::RunTool("info " + seq + " --check");
    EXPECT_NE(info.code, 0);
    EXPECT_NE(info.output.find("sequences/00/voxels: " + why), std::string::npos) << info.output;
    const test::RunResult good = test::RunTool(
        "info " + (test::PackData::Get().Root() / "sequences/08").string() + " --check");
    EXPECT_EQ(good.code, 0) << good.output;
    EXPECT_NE(good.output.find("08/voxels: the current voxel release"), std::string::npos)
        << good.output;

    const std::string recipe = test::RecipeFile(d.path());
    struct Case {
        std::string name, args;
        fs::path out;
    };
    const std::vector<Case> cases = {
        {"refine", "refine " + seq + "/voxels " + seq + " " + (d / "refined").string(),
         d / "refined"},
        {"pack build",
         "pack build " + r + " " + (d / "pack").string() + " --recipe " + recipe +
             " --variants refined",
         d / "pack"},
        {"eval",
         "eval --dataset " + r + " --predictions " + r + "/pred --sequences 08 --output " +
             (d / "scores").string() + "/",
         d / "scores"}};
    // Predictions for eval: the ground truth itself, as a submission.
    const fs::path pred = root / "pred/sequences/08/predictions";
    fs::create_directories(pred);
    for (const int f : io::ListFrames(root / "sequences/08/voxels", ".label"))
        fs::copy_file(root / "sequences/08/voxels" / (io::FrameName(f) + ".label"),
                      pred / (io::FrameName(f) + ".label"));
    for (const Case& c : cases) {
        const test::RunResult refused = test::RunTool(c.args);
        EXPECT_NE(refused.code, 0) << c.name;
        EXPECT_NE(refused.output.find(why), std::string::npos) << c.name << ": " << refused.output;
        EXPECT_NE(refused.output.find("--allow-shifted-voxels"), std::string::npos) << c.name;
        EXPECT_FALSE(fs::exists(c.out)) << c.name << " wrote " << c.out;
        const test::RunResult allowed = test::RunTool(c.args + " --allow-shifted-voxels");
        EXPECT_EQ(allowed.code, 0) << c.name << ": " << allowed.output;
    }
}

}  // namespace
}  // namespace occ::fusion
