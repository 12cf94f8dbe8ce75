#include <gtest/gtest.h>

#include "TinySequence.hpp"
#include "occ/core/Error.hpp"
#include "occ/io/KittiSequence.hpp"

namespace occ::io {
namespace {

TEST(KittiSequence, OpensAValidSequence) {
    test::TempDir root;
    const fs::path dir = root / "sequences/08";
    test::WriteTinySequence(dir, 12, 4);
    const KittiSequence seq = KittiSequence::Open(dir);
    EXPECT_EQ(seq.Name(), "08");
    EXPECT_EQ(seq.NumScans(), 12);
    EXPECT_TRUE(seq.HasLabels());
    EXPECT_TRUE(seq.HasTimes());
    EXPECT_EQ(seq.VoxelFrames(), (std::vector<int>{0, 5, 10}));
    // Camera moves 3 m forward (cam z) at scan 3 -> 3 m along velodyne x.
    EXPECT_NEAR(seq.Pose(3)(0, 3), 3.0f, 1e-5f);
    EXPECT_NEAR(seq.Pose(3)(1, 3), 0.0f, 1e-5f);
    EXPECT_NEAR(seq.Pose(3)(2, 3), 0.0f, 1e-5f);
    EXPECT_EQ(seq.Pose(3), VelodynePose(seq.CameraPose(3), seq.GetCalib().Tr()));
    const LabeledScan scan = seq.Load(11);
    EXPECT_EQ(scan.points.rows(), 4);
    EXPECT_EQ(scan.labels.size(), 4u);
    EXPECT_EQ(SemanticOf(scan.labels[1]), 252);
    EXPECT_EQ(InstanceOf(scan.labels[1]), 7);
    EXPECT_EQ(seq.VoxelPath(5, "label").filename(), "000005.label");
    EXPECT_THROW(seq.Pose(12), Error);
}

TEST(KittiSequence, VoxelFramesEndAtTheLastScan) {
    for (const auto& [scans, frames] : std::vector<std::pair<int, std::vector<int>>>{
             {1, {0}}, {5, {0}}, {6, {0, 5}}, {10, {0, 5}}, {11, {0, 5, 10}}}) {
        test::TempDir root;
        test::WriteTinySequence(root / "00", scans, 1);
        EXPECT_EQ(KittiSequence::Open(root / "00").VoxelFrames(), frames) << scans;
    }
}

TEST(KittiSequence, SequenceWithoutLabelsOrTimes) {
    test::TempDir root;
    const fs::path dir = root / "11";
    test::WriteTinySequence(dir, 3, 2);
    fs::remove_all(dir / "labels");
    fs::remove(dir / "times.txt");
    const KittiSequence seq = KittiSequence::Open(dir);
    EXPECT_FALSE(seq.HasLabels());
    EXPECT_FALSE(seq.HasTimes());
    EXPECT_TRUE(seq.Load(0).labels.empty());
    EXPECT_NE(test::ErrorOf([&] { seq.LoadLabels(0, 2); }).find("no point labels"),
              std::string::npos);
}

class KittiSequenceErrors : public ::testing::Test {
  protected:
    void SetUp() override { test::WriteTinySequence(dir_, 7, 3); }
    std::string OpenError() const {
        return test::ErrorOf([&] { KittiSequence::Open(dir_).Load(4); });
    }
    test::TempDir root_;
    fs::path dir_ = root_ / "08";
};

TEST_F(KittiSequenceErrors, MissingPoses) {
    fs::remove(dir_ / "poses.txt");
    EXPECT_NE(OpenError().find("08/poses.txt: missing"), std::string::npos) << OpenError();
}

TEST_F(KittiSequenceErrors, TooFewPoses) {
    test::WriteText(dir_ / "poses.txt", "1 0 0 0 0 1 0 0 0 0 1 0\n");
    EXPECT_NE(OpenError().find("08/poses.txt: 1 poses but velodyne/ has 7 scans"),
              std::string::npos)
        << OpenError();
}

TEST_F(KittiSequenceErrors, TimesCount) {
    test::WriteText(dir_ / "times.txt", "0\n0.1\n");
    EXPECT_NE(OpenError().find("08/times.txt: 2 times but velodyne/ has 7 scans"),
              std::string::npos)
        << OpenError();
}

TEST_F(KittiSequenceErrors, MissingCalib) {
    fs::remove(dir_ / "calib.txt");
    EXPECT_NE(OpenError().find("08/calib.txt: missing"), std::string::npos) << OpenError();
}

TEST_F(KittiSequenceErrors, GapInScans) {
    fs::remove(dir_ / "velodyne/000003.bin");
    EXPECT_NE(OpenError().find("velodyne/000003.bin: missing"), std::string::npos) << OpenError();
}

TEST_F(KittiSequenceErrors, LabelFileMissing) {
    fs::remove(dir_ / "labels/000006.label");
    EXPECT_NE(OpenError().find("6 label files but velodyne/ has 7 scans"), std::string::npos)
        << OpenError();
}

TEST_F(KittiSequenceErrors, LabelCountMismatch) {
    WritePointLabels(dir_ / "labels/000004.label", {1, 2, 3, 4});
    EXPECT_NE(OpenError().find(
                  "08/labels/000004.label: 4 labels but 08/velodyne/000004.bin has 3 points"),
              std::string::npos)
        << OpenError();
}

TEST_F(KittiSequenceErrors, BadScanName) {
    test::WriteRaw(dir_ / "velodyne/scan.bin", {});
    EXPECT_NE(OpenError().find("velodyne/scan.bin: not a six-digit frame name"), std::string::npos)
        << OpenError();
}

TEST_F(KittiSequenceErrors, NotADirectory) {
    EXPECT_NE(test::ErrorOf([&] { KittiSequence::Open(root_ / "nope"); }).find("not a directory"),
              std::string::npos);
    fs::remove_all(dir_ / "velodyne");
    EXPECT_NE(OpenError().find("08/velodyne: missing"), std::string::npos) << OpenError();
}

}  // namespace
}  // namespace occ::io
