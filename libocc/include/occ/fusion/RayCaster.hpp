#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "occ/core/GridSpec.hpp"
#include "occ/fusion/FusionConfig.hpp"

namespace occ::fusion {

/// `.occluded` and `.invalid` of one frame (one byte 0/1 per voxel, file order).
struct Masks {
    std::vector<std::uint8_t> occluded;
    std::vector<std::uint8_t> invalid;
    std::int64_t casts =
        0;  ///< rays actually traversed (the rest came from the cache or were skipped)
    std::int64_t steps = 0;  ///< voxel steps over all rays
};

/// Computes the masks of an occupancy grid.
/// occluded: the ray from the voxel centre toward the current sensor origin (0, 0, 0) hits an
/// occupied voxel inside the grid (occupied voxels included). invalid: not occupied, and the rays
/// toward the current origin AND toward every sensor position in `origins` (anchor frame, in
/// casting order) are all blocked. kOfficial reproduces the official voxelizer bit for bit
/// (per-pass cache, shell visiting order, index-0 and endpoint quirks); kGeometric casts every ray
/// fully (no cache) with exact boundaries. Thread-safe (no shared state); kGeometric uses TBB.
Masks ComputeMasks(const std::vector<std::uint8_t>& occupied, const GridSpec& grid,
                   const std::vector<Eigen::Vector3f>& origins, MaskMode mode);

/// The official visiting order of voxels in a pass: "shells" from the far x plane inward (see
/// shared/spec/semantickitti.md section 4.8), as linear file indices, repeat visits included.
std::vector<std::uint32_t> OfficialVisitOrder(const GridSpec& grid);

namespace reference {

/// A direct, unoptimised transcription of the official VoxelGrid::updateOcclusions /
/// updateInvalid / occludedBy (int32 states holding occluder indices in the official x-fastest
/// index space, one std::vector per ray, every voxel visited in every pass). The oracle the fast
/// path is tested against and the baseline of the benchmarks.
Masks ComputeMasksOfficial(const std::vector<std::uint8_t>& occupied, const GridSpec& grid,
                           const std::vector<Eigen::Vector3f>& origins);

}  // namespace reference

}  // namespace occ::fusion
