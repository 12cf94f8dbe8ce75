#include <gtest/gtest.h>

#include "TestUtil.hpp"
#include "occ/core/Error.hpp"
#include "occ/io/Files.hpp"

namespace occ::io {
namespace {

TEST(Files, WriteAtomicLeavesOnlyTheFinalFile) {
    test::TempDir dir;
    WriteAtomic(dir / "a.bin", std::vector<std::uint8_t>{1, 2, 3});
    EXPECT_EQ(test::ReadRaw(dir / "a.bin"), (std::vector<std::uint8_t>{1, 2, 3}));
    WriteAtomic(dir / "a.bin", std::string("xy"));  // replaces
    EXPECT_EQ(test::ReadRaw(dir / "a.bin"), (std::vector<std::uint8_t>{'x', 'y'}));
    int files = 0;
    for (const auto& e : fs::directory_iterator(dir.path())) {
        (void)e;
        ++files;
    }
    EXPECT_EQ(files, 1);
}

TEST(Files, WriteIntoMissingDirectoryFailsCleanly) {
    test::TempDir dir;
    const std::string msg =
        test::ErrorOf([&] { WriteAtomic(dir / "no/such/x.bin", std::string("x")); });
    EXPECT_NE(msg.find("x.bin: cannot write"), std::string::npos) << msg;
    EXPECT_FALSE(fs::exists(dir / "no"));
}

TEST(Files, ReadArrayChecksGrouping) {
    test::TempDir dir;
    test::WriteRaw(dir / "x.bin", std::vector<std::uint8_t>(20, 0));
    EXPECT_EQ(ReadArray<float>(dir / "x.bin", 1, "f").size(), 5u);
    const std::string msg =
        test::ErrorOf([&] { ReadArray<float>(dir / "x.bin", 4, "4 float32 per point"); });
    EXPECT_NE(msg.find("size 20 bytes is not a multiple of 16"), std::string::npos) << msg;
    EXPECT_THROW(ReadArray<float>(dir / "missing.bin", 1, "f"), Error);
}

TEST(Files, NamesAndShortPaths) {
    EXPECT_EQ(FrameName(0), "000000");
    EXPECT_EQ(FrameName(4540), "004540");
    EXPECT_EQ(ShortPath("/data/sequences/08/labels/000012.label"), "08/labels/000012.label");
    EXPECT_EQ(ShortPath("/data/sequences/08/poses.txt", 2), "08/poses.txt");
}

TEST(ReadExactInChunks, PiecesInOrderCoverTheFileAndSizesAreChecked) {
    test::TempDir d;
    std::vector<std::uint8_t> bytes(1000);
    for (std::size_t i = 0; i < bytes.size(); ++i) bytes[i] = static_cast<std::uint8_t>(i * 7 + 3);
    test::WriteRaw(d / "f.bin", bytes);
    std::vector<std::uint8_t> buffer, seen;
    std::vector<std::size_t> offsets;
    ReadExactInChunks(d / "f.bin", 1000, "test", 64, buffer,
                      [&](const std::uint8_t* data, std::size_t offset, std::size_t size) {
                          offsets.push_back(offset);
                          EXPECT_EQ(offset, seen.size());
                          EXPECT_LE(size, 64u);
                          seen.insert(seen.end(), data, data + size);
                      });
    EXPECT_EQ(seen, bytes);
    ASSERT_EQ(offsets.size(), 16u);  // 15 pieces of 64 and one of 40
    EXPECT_EQ(offsets.back(), 960u);
    EXPECT_GE(buffer.capacity(), 64u);  // one piece, kept for the next file
    const std::string msg = test::ErrorOf([&] {
        ReadExactInChunks(d / "f.bin", 1002, "2 bytes per voxel", 64, buffer,
                          [](const std::uint8_t*, std::size_t, std::size_t) {});
    });
    EXPECT_NE(msg.find("f.bin: 1000 bytes, expected 1002 (2 bytes per voxel)"), std::string::npos)
        << msg;
    EXPECT_NE(test::ErrorOf([&] {
                  ReadExactInChunks(d / "none.bin", 4, "x", 64, buffer,
                                    [](const std::uint8_t*, std::size_t, std::size_t) {});
              }).find("none.bin: cannot open"),
              std::string::npos);
}

}  // namespace
}  // namespace occ::io
