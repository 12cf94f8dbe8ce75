#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "occ/core/GridSpec.hpp"

namespace occ::pack {

/// Version of the pack format (docs/pack-format.md): frame files and manifest.
inline constexpr int kFormatVersion = 1;
/// Categories counted per frame: train ids 0..19, then 255 (ignored) at index 20.
inline constexpr int kCountSlots = 21;
using ClassCounts = std::array<std::int64_t, kCountSlots>;

/// One frame of a pack variant: train ids (0 empty, 1..19, 255 ignored) and the invalid mask (one
/// byte 0/1 per voxel), both in SemanticKITTI file order. Every invalid voxel has label 255.
struct PackFrame {
    std::vector<std::uint8_t> labels;
    std::vector<std::uint8_t> invalid;
};

/// The bytes of a frame file `NNNNNN.occ`: a 32-byte little-endian header (magic "OCCNLPK1",
/// format version, grid dims, content size) and one zstd frame, with its checksum, of the content
/// labels[N] followed by the invalid mask packed 1 bit per voxel (numpy packbits order).
/// Deterministic for a given zstd version and level.
std::vector<std::uint8_t> EncodeFrame(const PackFrame& frame, const GridSpec& grid, int zstd_level);

/// Parses a frame file; throws occ::Error("`what`: ...") for a wrong magic, version or grid, a
/// truncated or corrupted payload (zstd checksum), labels outside 0..19/255, or an invalid voxel
/// whose label is not 255.
PackFrame DecodeFrame(const std::vector<std::uint8_t>& bytes, const GridSpec& grid,
                      const std::string& what);

/// SHA-256 of the content (labels, then the packed invalid mask): the same whatever the zstd
/// version, so two builds of a pack agree on it even if their compressed bytes differ.
std::string ContentHash(const PackFrame& frame);

/// Voxels per train id (index 20: 255).
ClassCounts CountClasses(const std::vector<std::uint8_t>& labels);

/// counts[clean][noisy]: voxels by their train id in two frames of the same grid, slots 0..19 and
/// 20 (= 255). The evaluated block [0..19][0..19] is the clean -> noisy transition matrix; row 20
/// and column 20 hold the voxels ignored on one side (or both).
using TransitionCounts = std::array<std::array<std::int64_t, kCountSlots>, kCountSlots>;

/// Adds the voxel transitions from `clean` to `noisy` (equal sizes) into `into`.
void CountTransitions(const std::vector<std::uint8_t>& clean,
                      const std::vector<std::uint8_t>& noisy, TransitionCounts& into);

}  // namespace occ::pack
