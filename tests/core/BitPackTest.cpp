#include <gtest/gtest.h>

#include <random>

#include "occ/core/BitPack.hpp"
#include "occ/core/Error.hpp"

namespace occ {
namespace {

TEST(BitPack, VoxelZeroIsMostSignificantBit) {
    std::vector<std::uint8_t> bits(16, 0);
    bits[0] = 1;
    EXPECT_EQ(PackBits(bits), (std::vector<std::uint8_t>{0x80, 0x00}));
    bits[0] = 0;
    bits[7] = 1;
    EXPECT_EQ(PackBits(bits), (std::vector<std::uint8_t>{0x01, 0x00}));
    bits[7] = 0;
    bits[8] = 1;
    bits[9] = 1;
    bits[15] = 1;
    EXPECT_EQ(PackBits(bits), (std::vector<std::uint8_t>{0x00, 0xC1}));
}

TEST(BitPack, NonZeroCountsAsSetAndTailIsPadded) {
    // 11 voxels: 1 0 1 1 0 0 0 1 | 1 1 1 -> 0xB1, 0xE0 (numpy.packbits pads with zeros).
    const std::vector<std::uint8_t> bits{7, 0, 1, 1, 0, 0, 0, 255, 1, 1, 1};
    EXPECT_EQ(PackBits(bits), (std::vector<std::uint8_t>{0xB1, 0xE0}));
    EXPECT_EQ(UnpackBits({0xB1, 0xE0}, 11),
              (std::vector<std::uint8_t>{1, 0, 1, 1, 0, 0, 0, 1, 1, 1, 1}));
}

TEST(BitPack, RandomRoundTrip) {
    std::mt19937 rng(42);
    for (std::size_t n : {std::size_t{0}, std::size_t{1}, std::size_t{8}, std::size_t{9},
                          std::size_t{1000}, std::size_t{4097}}) {
        std::vector<std::uint8_t> bits(n);
        for (auto& b : bits) b = static_cast<std::uint8_t>(rng() & 1u);
        const auto packed = PackBits(bits);
        EXPECT_EQ(packed.size(), (n + 7) / 8);
        EXPECT_EQ(UnpackBits(packed, n), bits);
    }
}

TEST(BitPack, ShortInputThrows) { EXPECT_THROW(UnpackBits({0xFF}, 9), Error); }

}  // namespace
}  // namespace occ
