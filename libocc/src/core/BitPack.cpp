#include "occ/core/BitPack.hpp"

#include "occ/core/Error.hpp"

namespace occ {

std::vector<std::uint8_t> PackBits(const std::vector<std::uint8_t>& bits) {
    std::vector<std::uint8_t> packed((bits.size() + 7) / 8, 0);
    const std::size_t full = bits.size() / 8;
    for (std::size_t b = 0; b < full; ++b) {
        const std::uint8_t* v = bits.data() + 8 * b;
        unsigned byte = 0;
        for (int i = 0; i < 8; ++i) byte = (byte << 1) | (v[i] != 0 ? 1u : 0u);
        packed[b] = static_cast<std::uint8_t>(byte);
    }
    for (std::size_t n = 8 * full; n < bits.size(); ++n) {
        if (bits[n] != 0) packed[full] |= static_cast<std::uint8_t>(0x80u >> (n % 8));
    }
    return packed;
}

std::vector<std::uint8_t> UnpackBits(const std::vector<std::uint8_t>& packed, std::size_t count) {
    if (packed.size() < (count + 7) / 8) {
        Fail("bit unpacking: ", packed.size(), " bytes hold fewer than ", count, " voxels");
    }
    std::vector<std::uint8_t> bits(count);
    for (std::size_t n = 0; n < count; ++n) {
        bits[n] = static_cast<std::uint8_t>((packed[n / 8] >> (7 - n % 8)) & 1u);
    }
    return bits;
}

}  // namespace occ
