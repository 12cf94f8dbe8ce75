#include "occ/io/Png.hpp"

#include <png.h>
#include <zlib.h>

#include <array>
#include <cstring>
#include <fstream>
#include <memory>

#include "occ/core/Error.hpp"
#include "occ/io/Files.hpp"

namespace occ::io {

namespace {

constexpr std::array<std::uint8_t, 8> kSignature = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};

std::uint32_t BigEndian32(const std::uint8_t* p) {
    return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) |
           std::uint32_t{p[3]};
}

// Signature (8 bytes), then the IHDR chunk: length 13, "IHDR", width, height, depth, colour type.
PngHeader ParseHeader(const std::uint8_t* data, std::size_t size, const std::string& what) {
    if (size < 8 || std::memcmp(data, kSignature.data(), kSignature.size()) != 0)
        Fail(what, ": not a PNG file (no PNG signature)");
    if (size < 8 + 8 + 13) Fail(what, ": truncated PNG (", size, " bytes, no complete header)");
    if (BigEndian32(data + 8) != 13 || std::memcmp(data + 12, "IHDR", 4) != 0)
        Fail(what, ": corrupt PNG (the first chunk is not IHDR)");
    PngHeader h;
    const std::uint32_t w = BigEndian32(data + 16);
    const std::uint32_t ht = BigEndian32(data + 20);
    if (w == 0 || ht == 0 || w > 100000 || ht > 100000)
        Fail(what, ": corrupt PNG (size ", w, " x ", ht, ")");
    h.width = static_cast<int>(w);
    h.height = static_cast<int>(ht);
    h.bit_depth = data[24];
    h.color_type = data[25];
    return h;
}

struct ImageGuard {
    png_image* image;
    ~ImageGuard() { png_image_free(image); }
};

}  // namespace

std::string PngHeader::Describe() const {
    const char* kind = color_type == 0   ? "gray"
                       : color_type == 2 ? "RGB"
                       : color_type == 3 ? "palette"
                       : color_type == 4 ? "gray + alpha"
                       : color_type == 6 ? "RGBA"
                                         : "unknown colour type";
    return std::to_string(bit_depth) + "-bit " + kind;
}

PngHeader ReadPngHeader(const fs::path& path) {
    const std::vector<std::uint8_t> head = ReadHead(path, 33);
    return ParseHeader(head.data(), head.size(), ShortPath(path));
}

RgbImage DecodeRgbPng(const std::vector<std::uint8_t>& bytes, const std::string& what) {
    const PngHeader h = ParseHeader(bytes.data(), bytes.size(), what);
    if (!h.IsRgb8()) {
        Fail(what, ": ", h.Describe(), " PNG (", h.width, " x ", h.height,
             "); expected 8-bit RGB as SemanticKITTI's image_2");
    }
    png_image image;
    std::memset(&image, 0, sizeof image);
    image.version = PNG_IMAGE_VERSION;
    const ImageGuard guard{&image};
    if (png_image_begin_read_from_memory(&image, bytes.data(), bytes.size()) == 0)
        Fail(what, ": corrupt PNG (", image.message, ")");
    image.format = PNG_FORMAT_RGB;
    RgbImage out(h.width, h.height);
    if (png_image_finish_read(&image, nullptr, out.rgb.data(), 0, nullptr) == 0)
        Fail(what, ": truncated or corrupt PNG data (", image.message, ")");
    return out;
}

RgbImage ReadRgbPng(const fs::path& path) { return DecodeRgbPng(ReadBytes(path), ShortPath(path)); }

std::vector<std::uint8_t> EncodeRgbPng(const RgbImage& img) {
    if (img.width <= 0 || img.height <= 0 ||
        img.rgb.size() !=
            static_cast<std::size_t>(img.width) * static_cast<std::size_t>(img.height) * 3)
        Fail("PNG encoder: image ", img.width, " x ", img.height, " has ", img.rgb.size(),
             " bytes");
    // Written with zlib directly: every row with the Sub filter (each byte minus the byte of the
    // pixel to its left), deflated at level 3 -- several times faster than libpng's defaults and
    // a few per cent larger. Deterministic: the same pixels give the same bytes.
    const std::size_t row = static_cast<std::size_t>(img.width) * 3;
    std::vector<std::uint8_t> raw((row + 1) * static_cast<std::size_t>(img.height));
    for (std::size_t y = 0; y < static_cast<std::size_t>(img.height); ++y) {
        std::uint8_t* out = raw.data() + y * (row + 1);
        const std::uint8_t* in = img.rgb.data() + y * row;
        out[0] = 1;  // Sub
        for (std::size_t i = 0; i < row; ++i)
            out[1 + i] = static_cast<std::uint8_t>(in[i] - (i >= 3 ? in[i - 3] : 0));
    }
    uLongf packed = compressBound(static_cast<uLong>(raw.size()));
    std::vector<std::uint8_t> idat(packed);
    if (compress2(idat.data(), &packed, raw.data(), static_cast<uLong>(raw.size()), 3) != Z_OK)
        Fail("PNG encoder: zlib failed");
    idat.resize(packed);
    std::vector<std::uint8_t> png(kSignature.begin(), kSignature.end());
    const auto chunk = [&](const char* kind, const std::uint8_t* data, std::size_t size) {
        const auto be32 = [&](std::uint32_t v) {
            for (int shift = 24; shift >= 0; shift -= 8)
                png.push_back(static_cast<std::uint8_t>(v >> shift));
        };
        be32(static_cast<std::uint32_t>(size));
        const std::size_t start = png.size();
        png.insert(png.end(), kind, kind + 4);
        png.insert(png.end(), data, data + size);
        be32(static_cast<std::uint32_t>(
            crc32(0, png.data() + start, static_cast<uInt>(png.size() - start))));
    };
    std::uint8_t ihdr[13] = {0};
    for (int k = 0; k < 4; ++k) {
        ihdr[k] = static_cast<std::uint8_t>(static_cast<std::uint32_t>(img.width) >> (24 - 8 * k));
        ihdr[4 + k] =
            static_cast<std::uint8_t>(static_cast<std::uint32_t>(img.height) >> (24 - 8 * k));
    }
    ihdr[8] = 8;  // bit depth
    ihdr[9] = 2;  // RGB
    chunk("IHDR", ihdr, sizeof ihdr);
    chunk("IDAT", idat.data(), idat.size());
    chunk("IEND", nullptr, 0);
    return png;
}

void WriteRgbPng(const fs::path& path, const RgbImage& image) {
    WriteAtomic(path, EncodeRgbPng(image));
}

}  // namespace occ::io
