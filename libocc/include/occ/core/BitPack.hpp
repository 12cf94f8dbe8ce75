#pragma once

#include <cstdint>
#include <vector>

namespace occ {

/// Packs one byte per voxel (0 = false, anything else = true) into 1 bit per voxel, SemanticKITTI
/// order: byte b holds voxels 8b..8b+7 and voxel 8b is the MOST significant bit (numpy packbits).
/// The last byte is zero-padded.
std::vector<std::uint8_t> PackBits(const std::vector<std::uint8_t>& bits);

/// Inverse of PackBits: `count` voxels (0/1 each) from ceil(count/8) packed bytes.
/// Throws occ::Error if `packed` is too short.
std::vector<std::uint8_t> UnpackBits(const std::vector<std::uint8_t>& packed, std::size_t count);

}  // namespace occ
