#include <gtest/gtest.h>

#include "TestUtil.hpp"
#include "occ/core/Error.hpp"
#include "occ/io/ClassTableIo.hpp"
#include "occ/io/Files.hpp"
#include "occ/io/VoxelIo.hpp"

namespace occ::io {
namespace {

TEST(VoxelBits, GoldenBytesAtTheGridCorners) {
    test::TempDir dir;
    const GridSpec g;
    std::vector<std::uint8_t> bits(static_cast<std::size_t>(g.NumVoxels()), 0);
    bits[static_cast<std::size_t>(g.Linear(0, 0, 0))] = 1;       // byte 0, MSB
    bits[static_cast<std::size_t>(g.Linear(0, 0, 9))] = 1;       // byte 1, bit 6
    bits[static_cast<std::size_t>(g.Linear(255, 255, 31))] = 1;  // last byte, LSB
    bits[static_cast<std::size_t>(g.Linear(1, 0, 0))] = 1;       // n = 8192 -> byte 1024, MSB
    WriteVoxelBits(dir / "000000.invalid", bits, g);
    std::vector<std::uint8_t> expect(262144, 0);
    expect[0] = 0x80;
    expect[1] = 0x40;
    expect[1024] = 0x80;
    expect[262143] = 0x01;
    EXPECT_EQ(test::ReadRaw(dir / "000000.invalid"), expect);
    EXPECT_EQ(ReadVoxelBits(dir / "000000.invalid", g), bits);
}

TEST(VoxelBits, WrongSize) {
    test::TempDir dir;
    fs::create_directories(dir / "voxels");
    test::WriteRaw(dir / "voxels/000005.bin", std::vector<std::uint8_t>(262143, 0));
    const std::string msg =
        test::ErrorOf([&] { ReadVoxelBits(dir / "voxels/000005.bin", GridSpec{}); });
    EXPECT_NE(msg.find("voxels/000005.bin: 262143 bytes, expected 262144"), std::string::npos)
        << msg;
    EXPECT_THROW(WriteVoxelBits(dir / "x.bin", std::vector<std::uint8_t>(10), GridSpec{}), Error);
}

TEST(VoxelLabels, GoldenBytesAndValidation) {
    test::TempDir dir;
    GridSpec g;
    g.dims = {2, 2, 2};
    // uint16 little-endian raw ids: voxel 1 = 252 (0x00FC), voxel 7 = 40 (0x0028).
    test::WriteRaw(dir / "a.label", {0, 0, 0xFC, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0x28, 0});
    const auto labels = ReadVoxelLabels(dir / "a.label", g, &DefaultClassTable());
    EXPECT_EQ(labels, (std::vector<std::uint16_t>{0, 252, 0, 0, 0, 0, 0, 40}));
    WriteVoxelLabels(dir / "b.label", labels, g);
    EXPECT_EQ(test::ReadRaw(dir / "b.label"), test::ReadRaw(dir / "a.label"));
    test::WriteRaw(dir / "c.label", {0, 0, 0xFC, 0, 0, 0, 0x07, 0, 0, 0, 0, 0, 0, 0, 0x28, 0});
    const std::string msg =
        test::ErrorOf([&] { ReadVoxelLabels(dir / "c.label", g, &DefaultClassTable()); });
    EXPECT_NE(msg.find("voxel 3 (0,1,1) has unknown raw id 7"), std::string::npos) << msg;
    test::WriteRaw(dir / "d.label", std::vector<std::uint8_t>(14, 0));
    EXPECT_NE(
        test::ErrorOf([&] { ReadVoxelLabels(dir / "d.label", g); }).find("7 voxels but the grid"),
        std::string::npos);
}

TEST(VoxelFrame, RoundTripAllFour) {
    test::TempDir dir;
    GridSpec g;
    g.dims = {4, 3, 5};  // 60 voxels: not a multiple of 8, so the padding is exercised
    VoxelFrame f;
    for (int n = 0; n < 60; ++n) {
        f.input.push_back(static_cast<std::uint8_t>(n % 3 == 0));
        f.labels.push_back(static_cast<std::uint16_t>(n % 7 == 0 ? 252 : 0));
        f.invalid.push_back(static_cast<std::uint8_t>(n % 5 == 0));
        f.occluded.push_back(static_cast<std::uint8_t>(n % 2 == 0));
    }
    WriteVoxelFrame(dir.path(), "000010", f, g);
    EXPECT_EQ(fs::file_size(dir / "000010.bin"), 8u);
    const VoxelFrame back = ReadVoxelFrame(dir.path(), "000010", g);
    EXPECT_EQ(back.input, f.input);
    EXPECT_EQ(back.labels, f.labels);
    EXPECT_EQ(back.invalid, f.invalid);
    EXPECT_EQ(back.occluded, f.occluded);
    const VoxelFrame partial = ReadVoxelFrame(dir.path(), "000010", g, {"occluded", "bin"});
    EXPECT_TRUE(partial.occluded.empty());
    EXPECT_TRUE(partial.input.empty());
    EXPECT_EQ(partial.labels, f.labels);
}

TEST(GridOfVoxelDir, ManifestsOrSemanticKitti) {
    test::TempDir dir;
    EXPECT_EQ(GridOfVoxelDir(dir.path()), GridSpec::SemanticKitti());
    test::WriteText(
        dir / "refine.json",
        "{\"grid\": {\"origin\": [1, -2, -3], \"voxel_size\": 0.4, \"dims\": [8, 6, 4]}}");
    const GridSpec g = GridOfVoxelDir(dir.path());
    EXPECT_EQ(g.dims, (std::array<int, 3>{8, 6, 4}));
    EXPECT_EQ(g.voxel_size, 0.4f);
    EXPECT_EQ(g.origin, Eigen::Vector3f(1, -2, -3));
    test::WriteText(dir / "voxelize.json",
                    "{\"grid\": {\"origin\": [0, 0], \"voxel_size\": 0.2, \"dims\": [8, 6, 4]}}");
    EXPECT_NE(test::ErrorOf([&] {
                  GridOfVoxelDir(dir.path());
              }).find("voxelize.json: grid.origin needs 3 values"),
              std::string::npos);
    test::WriteText(dir / "voxelize.json", "{not json");
    EXPECT_NE(
        test::ErrorOf([&] { GridOfVoxelDir(dir.path()); }).find("voxelize.json: not valid JSON"),
        std::string::npos);
    test::WriteText(dir / "voxelize.json",
                    "{\"grid\": {\"origin\": [0, 0, 0], \"voxel_size\": -1, \"dims\": [8, 6, 4]}}");
    EXPECT_NE(test::ErrorOf([&] { GridOfVoxelDir(dir.path()); }).find("voxelize.json: "),
              std::string::npos);
}

TEST(ReadExactInto, SizeMustMatch) {
    test::TempDir dir;
    test::WriteRaw(dir / "a.label", std::vector<std::uint8_t>(10, 7));
    std::vector<std::uint8_t> buf;
    ReadExactInto(dir / "a.label", 10, "test", buf);
    EXPECT_EQ(buf, std::vector<std::uint8_t>(10, 7));
    EXPECT_NE(test::ErrorOf([&] {
                  ReadExactInto(dir / "a.label", 12, "uint16 per voxel", buf);
              }).find("a.label: 10 bytes, expected 12 (uint16 per voxel)"),
              std::string::npos);
    EXPECT_NE(
        test::ErrorOf([&] { ReadExactInto(dir / "b.label", 12, "x", buf); }).find("cannot open"),
        std::string::npos);
}

}  // namespace
}  // namespace occ::io
