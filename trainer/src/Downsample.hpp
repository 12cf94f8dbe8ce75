#pragma once

#include <cstdint>
#include <vector>

#include "occ/core/GridSpec.hpp"

namespace occ::train {

/// The grid of `grid` coarsened by `factor` on every axis (dims must divide).
GridSpec Coarsen(const GridSpec& grid, int factor);

/// Labels (train ids, 255 ignored) coarsened by `factor` with the rule of LMSCNet's label
/// downscaling: a block whose empty + ignored voxels are more than 95 % of it becomes empty or
/// ignored, whichever is more frequent (empty on a tie); otherwise it takes its most frequent class
/// (lowest id on a tie). factor 1 copies.
std::vector<std::uint8_t> DownsampleLabels(const std::vector<std::uint8_t>& labels,
                                           const GridSpec& grid, int factor);

/// Occupancy (0/1) coarsened by `factor`: a block is occupied if any voxel of it is.
std::vector<std::uint8_t> DownsampleOccupancy(const std::vector<std::uint8_t>& occupied,
                                              const GridSpec& grid, int factor);

/// The inverse for predictions: each coarse voxel fills its factor^3 fine voxels.
std::vector<std::uint8_t> Upsample(const std::vector<std::uint8_t>& coarse, const GridSpec& fine,
                                   int factor);

}  // namespace occ::train
