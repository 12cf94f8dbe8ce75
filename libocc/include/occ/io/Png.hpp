#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace occ::io {

namespace fs = std::filesystem;

/// An 8-bit RGB image, rows top to bottom, 3 bytes a pixel (R, G, B).
struct RgbImage {
    int width = 0;
    int height = 0;
    std::vector<std::uint8_t> rgb;

    RgbImage() = default;
    RgbImage(int w, int h)
        : width(w),
          height(h),
          rgb(static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 3, 0) {}
    std::uint8_t* At(int x, int y) {
        return rgb.data() + (static_cast<std::size_t>(y) * static_cast<std::size_t>(width) +
                             static_cast<std::size_t>(x)) *
                                3;
    }
    const std::uint8_t* At(int x, int y) const {
        return rgb.data() + (static_cast<std::size_t>(y) * static_cast<std::size_t>(width) +
                             static_cast<std::size_t>(x)) *
                                3;
    }
};

/// What a PNG's header (IHDR) says, read without decoding the image.
struct PngHeader {
    int width = 0;
    int height = 0;
    int bit_depth = 0;
    int color_type = 0;  ///< 0 gray, 2 RGB, 3 palette, 4 gray + alpha, 6 RGBA
    /// "8-bit RGB", "16-bit gray", ...: for messages.
    std::string Describe() const;
    bool IsRgb8() const { return bit_depth == 8 && color_type == 2; }
};

/// The header of a PNG file. Throws occ::Error naming the file when it is missing, shorter than a
/// header, or not a PNG.
PngHeader ReadPngHeader(const fs::path& path);

/// Decodes an 8-bit RGB PNG (SemanticKITTI's image_2). Anything else is refused with a one-line
/// occ::Error naming the file: not a PNG, gray, palette, alpha, 16-bit, truncated or corrupt data.
/// Decoding uses libpng's simplified API (no setjmp in our code).
RgbImage ReadRgbPng(const fs::path& path);
/// The same from bytes in memory; `what` names the source in messages.
RgbImage DecodeRgbPng(const std::vector<std::uint8_t>& bytes, const std::string& what);

/// An 8-bit RGB PNG of `image` (Sub filter, zlib level 3), a pure function of the pixels
/// (byte-identical on every run).
std::vector<std::uint8_t> EncodeRgbPng(const RgbImage& image);
/// Writes `image` as PNG atomically (WriteAtomic).
void WriteRgbPng(const fs::path& path, const RgbImage& image);

}  // namespace occ::io
