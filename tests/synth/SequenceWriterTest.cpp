#include <gtest/gtest.h>
#include <sys/wait.h>

#include "TestUtil.hpp"
#include "occ/core/Error.hpp"
#include "occ/io/ClassTableIo.hpp"
#include "occ/io/KittiSequence.hpp"
#include "occ/synth/SequenceWriter.hpp"

namespace occ::synth {
namespace {

namespace fs = std::filesystem;

std::map<std::string, std::vector<std::uint8_t>> AllFiles(const fs::path& dir) {
    std::map<std::string, std::vector<std::uint8_t>> files;
    for (const auto& e : fs::recursive_directory_iterator(dir)) {
        if (e.is_regular_file())
            files[fs::relative(e.path(), dir).string()] = test::ReadRaw(e.path());
    }
    return files;
}

TEST(SequenceWriter, IdenticalBytesWhateverTheThreadCount) {
    test::TempDir a;
    test::TempDir b;
    const Scenario sc(LoadSynthPreset("tiny"), 21, 12);
    SynthWriteOptions one;
    one.sequence = "08";
    one.threads = 1;
    SynthWriteOptions two = one;
    two.threads = 2;
    WriteSyntheticSequence(a.path(), sc, one);
    // A second scenario object from the same seed: nothing depends on state left in the first.
    WriteSyntheticSequence(b.path(), Scenario(LoadSynthPreset("tiny"), 21, 12), two);
    const auto fa = AllFiles(a / "sequences/08");
    const auto fb = AllFiles(b / "sequences/08");
    EXPECT_EQ(fa.size(),
              12u * 3u + 5u);  // scans, labels, images, poses, calib, times, 2 truth files
    EXPECT_TRUE(fa == fb);
}

TEST(SequenceWriter, OutputPassesTheReaders) {
    test::TempDir root;
    const Scenario sc(LoadSynthPreset("tiny"), 5, 11);
    SynthWriteOptions opt;
    const SynthSummary sum = WriteSyntheticSequence(root.path(), sc, opt);
    EXPECT_EQ(sum.scans, 11);
    const io::KittiSequence seq = io::KittiSequence::Open(root / "sequences/00");
    EXPECT_EQ(seq.NumScans(), 11);
    EXPECT_TRUE(seq.HasLabels());
    EXPECT_TRUE(seq.HasTimes());
    EXPECT_EQ(seq.VoxelFrames(), (std::vector<int>{0, 5, 10}));
    std::int64_t points = 0;
    for (int i = 0; i < seq.NumScans(); ++i) {
        const io::LabeledScan s = seq.Load(i);
        io::CheckPointLabels(s.labels, io::DefaultClassTable(), seq.LabelPath(i));
        points += s.points.rows();
        // Poses read back from text (float32) agree with the generator's.
        EXPECT_TRUE(seq.Pose(i).isApprox(sc.PoseInFirst(i).matrix().cast<float>(), 1e-4f)) << i;
    }
    EXPECT_EQ(points, sum.points);
    // The truth file reads back to what the scenario says.
    const auto boxes = ReadTruthBoxes(root / "sequences/00/truth/boxes.txt");
    std::size_t expected = 0;
    for (int i = 0; i < 11; ++i) expected += sc.Truth(i).size();
    ASSERT_EQ(boxes.size(), expected);
    const TruthBox& first = boxes.front();
    const TruthBox direct = sc.Truth(first.scan).front();
    EXPECT_EQ(first.instance, direct.instance);
    EXPECT_EQ(first.semantic, direct.semantic);
    EXPECT_TRUE(first.box_to_sensor.matrix().isApprox(direct.box_to_sensor.matrix(), 1e-6));
    EXPECT_TRUE(first.half.isApprox(direct.half, 1e-6));
}

TEST(SequenceWriter, RefusesToOverwriteWithoutForce) {
    test::TempDir root;
    const Scenario sc(LoadSynthPreset("tiny"), 5, 2);
    WriteSyntheticSequence(root.path(), sc, {});
    const std::string msg = test::ErrorOf([&] { WriteSyntheticSequence(root.path(), sc, {}); });
    EXPECT_NE(msg.find("sequences/00: holds earlier output of occnl synth; --force replaces it"),
              std::string::npos)
        << msg;
    SynthWriteOptions force;
    force.force = true;
    WriteSyntheticSequence(root.path(), Scenario(LoadSynthPreset("tiny"), 5, 3), force);
    EXPECT_EQ(io::KittiSequence::Open(root / "sequences/00").NumScans(), 3);
    // Nothing but the sequence is left behind (no temporary directories).
    int entries = 0;
    for (const auto& e : fs::directory_iterator(root / "sequences")) {
        (void)e;
        ++entries;
    }
    EXPECT_EQ(entries, 1);
}

TEST(SynthTool, WritesASequenceAndRejectsBadPresets) {
    test::TempDir root;
    const std::string tool = OCCNL_TOOL_PATH;
    const std::string ok = tool + " synth " + root.path().string() +
                           " --preset tiny --scans 3 --sequence 04 >/dev/null 2>&1";
    EXPECT_EQ(WEXITSTATUS(std::system(ok.c_str())), 0);
    EXPECT_TRUE(fs::exists(root / "sequences/04/velodyne/000002.bin"));
    test::WriteText(root / "bad.yaml", "lidar:\n  beamz: 3\n");
    const std::string bad = tool + " synth " + root.path().string() + " --preset " +
                            (root / "bad.yaml").string() + " --sequence 05 > " +
                            (root / "err.txt").string() + " 2>&1";
    EXPECT_EQ(WEXITSTATUS(std::system(bad.c_str())), 1);
    const std::vector<std::uint8_t> err = test::ReadRaw(root / "err.txt");
    const std::string text(err.begin(), err.end());
    EXPECT_NE(text.find("bad.yaml: lidar: unknown key 'beamz'"), std::string::npos) << text;
    EXPECT_FALSE(fs::exists(root / "sequences/05"));
}

}  // namespace
}  // namespace occ::synth
