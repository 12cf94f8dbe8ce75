#include <gtest/gtest.h>

#include "TestUtil.hpp"
#include "occ/core/Error.hpp"
#include "occ/io/Png.hpp"

namespace occ::io {
namespace {

using test::TempDir;

// tests/io/make_pngs.py writes the hand-made files with zlib alone (an independent encoder).
fs::path HandMadePngs(const TempDir& dir) {
    const std::string cmd = "/usr/bin/python3 " + std::string(OCCNL_TESTS_DIR) +
                            "/io/make_pngs.py " + dir.path().string();
    EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
    return dir.path();
}

std::string ErrorOf(const fs::path& path) {
    try {
        ReadRgbPng(path);
    } catch (const Error& e) {
        return e.what();
    }
    return "";
}

TEST(Png, DecodesAnIndependentlyEncodedRgbImage) {
    const TempDir dir;
    const RgbImage img = ReadRgbPng(HandMadePngs(dir) / "rgb8.png");
    ASSERT_EQ(img.width, 5);
    ASSERT_EQ(img.height, 3);
    for (int y = 0; y < 3; ++y) {
        for (int x = 0; x < 5; ++x) {
            EXPECT_EQ(img.At(x, y)[0], 10 * x + y);
            EXPECT_EQ(img.At(x, y)[1], 50 + 7 * y);
            EXPECT_EQ(img.At(x, y)[2], 255 - 13 * x - y);
        }
    }
    const PngHeader h = ReadPngHeader(dir / "rgb8.png");
    EXPECT_EQ(h.width, 5);
    EXPECT_EQ(h.height, 3);
    EXPECT_TRUE(h.IsRgb8());
}

TEST(Png, RefusesEveryOtherKindWithTheFileAndTheReasonNamed) {
    const TempDir dir;
    HandMadePngs(dir);
    const std::vector<std::pair<std::string, std::string>> cases = {
        {"gray8.png", "8-bit gray PNG (5 x 3); expected 8-bit RGB"},
        {"rgb16.png", "16-bit RGB PNG"},
        {"rgba8.png", "8-bit RGBA PNG"},
        {"palette.png", "8-bit palette PNG"},
        {"truncated.png", "truncated or corrupt PNG data"},
        {"header-only.png", "truncated PNG (20 bytes"},
        {"not-a-png.png", "not a PNG file"},
        {"corrupt.png", "PNG"},
        {"absent.png", "cannot open"}};
    for (const auto& [file, reason] : cases) {
        const std::string e = ErrorOf(dir / file);
        EXPECT_NE(e.find(file), std::string::npos) << file << ": " << e;
        EXPECT_NE(e.find(reason), std::string::npos) << file << ": " << e;
        EXPECT_EQ(e.find('\n'), std::string::npos) << "one line: " << e;
    }
}

TEST(Png, WritesWhatItReadsByteIdenticallyEveryTime) {
    const TempDir dir;
    RgbImage img(7, 4);
    for (std::size_t i = 0; i < img.rgb.size(); ++i)
        img.rgb[i] = static_cast<std::uint8_t>(i * 37 % 256);
    WriteRgbPng(dir / "out.png", img);
    const RgbImage back = ReadRgbPng(dir / "out.png");
    EXPECT_EQ(back.width, 7);
    EXPECT_EQ(back.height, 4);
    EXPECT_EQ(back.rgb, img.rgb);
    EXPECT_EQ(EncodeRgbPng(img), test::ReadRaw(dir / "out.png"));  // a pure function of the pixels
}

}  // namespace
}  // namespace occ::io
