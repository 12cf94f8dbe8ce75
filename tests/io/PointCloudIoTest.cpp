#include <gtest/gtest.h>

#include "TestUtil.hpp"
#include "occ/core/Error.hpp"
#include "occ/io/ClassTableIo.hpp"
#include "occ/io/PointCloudIo.hpp"

namespace occ::io {
namespace {

// Little-endian IEEE-754 float32 bytes, written by hand: 1.0f = 0x3F800000, -2.0f = 0xC0000000,
// 0.5f = 0x3F000000, 0.0f = 0, NaN = 0x7FC00000.
const std::vector<std::uint8_t> kTwoPoints = {
    0x00, 0x00, 0x80, 0x3F, 0x00, 0x00, 0x00, 0xC0, 0x00, 0x00, 0x00, 0x3F, 0x00, 0x00, 0x00, 0x00,
    0x00, 0x00, 0x00, 0xC0, 0x00, 0x00, 0x80, 0x3F, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x3F};

TEST(Velodyne, GoldenBytes) {
    test::TempDir dir;
    test::WriteRaw(dir / "000000.bin", kTwoPoints);
    const PointMatrix p = ReadVelodyne(dir / "000000.bin");
    ASSERT_EQ(p.rows(), 2);
    EXPECT_EQ(p(0, 0), 1.0f);
    EXPECT_EQ(p(0, 1), -2.0f);
    EXPECT_EQ(p(0, 2), 0.5f);
    EXPECT_EQ(p(0, 3), 0.0f);
    EXPECT_EQ(p(1, 0), -2.0f);
    EXPECT_EQ(p(1, 3), 0.5f);
    WriteVelodyne(dir / "copy.bin", p);
    EXPECT_EQ(test::ReadRaw(dir / "copy.bin"), kTwoPoints);
}

TEST(Velodyne, EmptyScanIsValid) {
    test::TempDir dir;
    test::WriteRaw(dir / "e.bin", {});
    EXPECT_EQ(ReadVelodyne(dir / "e.bin").rows(), 0);
}

TEST(Velodyne, TruncatedFile) {
    test::TempDir dir;
    fs::create_directories(dir / "velodyne");
    auto bytes = kTwoPoints;
    bytes.pop_back();
    test::WriteRaw(dir / "velodyne/000012.bin", bytes);
    const std::string msg = test::ErrorOf([&] { ReadVelodyne(dir / "velodyne/000012.bin"); });
    EXPECT_NE(msg.find("velodyne/000012.bin: size 31 bytes is not a multiple of 16"),
              std::string::npos)
        << msg;
}

TEST(Velodyne, NonFiniteCoordinateNamesThePoint) {
    test::TempDir dir;
    auto bytes = kTwoPoints;
    bytes[20] = 0x00;
    bytes[21] = 0x00;
    bytes[22] = 0xC0;
    bytes[23] = 0x7F;  // point 1, y = NaN
    test::WriteRaw(dir / "n.bin", bytes);
    const std::string msg = test::ErrorOf([&] { ReadVelodyne(dir / "n.bin"); });
    EXPECT_NE(msg.find("point 1 has a non-finite y"), std::string::npos) << msg;
    PointMatrix p = PointMatrix::Zero(3, 4);
    p(2, 0) = std::numeric_limits<float>::infinity();
    EXPECT_NE(
        test::ErrorOf([&] { WriteVelodyne(dir / "w.bin", p); }).find("point 2 has a non-finite x"),
        std::string::npos);
    EXPECT_FALSE(fs::exists(dir / "w.bin"));
}

TEST(PointLabels, GoldenBytesSplitSemanticAndInstance) {
    test::TempDir dir;
    // label 0x0005000A: semantic 10 (car), instance 5; label 0x00000028: road, no instance;
    // label 0x00FF00FC: moving-car (252), instance 255.
    test::WriteRaw(dir / "l.label",
                   {0x0A, 0x00, 0x05, 0x00, 0x28, 0x00, 0x00, 0x00, 0xFC, 0x00, 0xFF, 0x00});
    const auto labels = ReadPointLabels(dir / "l.label");
    ASSERT_EQ(labels.size(), 3u);
    EXPECT_EQ(SemanticOf(labels[0]), 10);
    EXPECT_EQ(InstanceOf(labels[0]), 5);
    EXPECT_EQ(SemanticOf(labels[1]), 40);
    EXPECT_EQ(InstanceOf(labels[1]), 0);
    EXPECT_EQ(SemanticOf(labels[2]), 252);
    EXPECT_EQ(InstanceOf(labels[2]), 255);
    EXPECT_EQ(MakeLabel(252, 255), 0x00FF00FCu);
    WritePointLabels(dir / "copy.label", labels);
    EXPECT_EQ(test::ReadRaw(dir / "copy.label"), test::ReadRaw(dir / "l.label"));
}

TEST(PointLabels, CountMismatchNamesBothFiles) {
    test::TempDir dir;
    fs::create_directories(dir / "labels");
    test::WriteRaw(dir / "labels/000012.label", std::vector<std::uint8_t>(12, 0));
    const std::string msg = test::ErrorOf(
        [&] { ReadPointLabels(dir / "labels/000012.label", 2, dir / "velodyne/000012.bin"); });
    EXPECT_NE(msg.find("labels/000012.label: 3 labels but"), std::string::npos) << msg;
    EXPECT_NE(msg.find("velodyne/000012.bin has 2 points"), std::string::npos) << msg;
    test::WriteRaw(dir / "labels/000013.label", std::vector<std::uint8_t>(6, 0));
    EXPECT_NE(test::ErrorOf([&] {
                  ReadPointLabels(dir / "labels/000013.label");
              }).find("not a multiple of 4"),
              std::string::npos);
}

TEST(PointLabels, UnknownSemanticId) {
    const std::vector<std::uint32_t> labels{MakeLabel(10, 1), MakeLabel(40, 0), MakeLabel(7, 0)};
    const std::string msg = test::ErrorOf(
        [&] { CheckPointLabels(labels, DefaultClassTable(), "/x/08/labels/000001.label"); });
    EXPECT_NE(msg.find("08/labels/000001.label: point 2 has unknown semantic id 7"),
              std::string::npos)
        << msg;
    EXPECT_NO_THROW(CheckPointLabels({MakeLabel(259, 3)}, DefaultClassTable(), "x"));
}

}  // namespace
}  // namespace occ::io
