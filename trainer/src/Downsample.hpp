#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "occ/core/GridSpec.hpp"

namespace occ::train {

/// The grid of `grid` coarsened by `factor` on every axis (dims must divide).
GridSpec Coarsen(const GridSpec& grid, int factor);

/// The two label-coarsening rules of the SSC literature.
enum class LabelDownscale {
    /// LMSCNet's `majority_pooling` (labels_downscale.py): the most frequent class among the
    /// block's non-empty, non-ignored voxels when there is one (lowest id on a tie), else empty if
    /// any voxel is empty, else ignored.
    kLmscnet,
    /// MonoScene's `_downsample_label`: a block whose empty + ignored voxels are more than 95 % of
    /// it becomes empty or ignored, whichever is more frequent (ignored on a tie: empty only when
    /// strictly more frequent); otherwise its most frequent class (lowest id on a tie).
    kMonoScene,
    /// ProtoOcc's `downsample_voxel` (its voxel head's x2 labels on SemanticKITTI): the largest
    /// class id 1..19 in the block when there is one; else torch.mode of its empty and ignored
    /// voxels: ignored only when strictly more frequent (CPU torch.mode takes the smaller value on
    /// a tie).
    kProtoOcc,
};

/// "lmscnet" | "monoscene" | "protoocc" (the config names); throws on anything else.
LabelDownscale ParseLabelDownscale(const std::string& name);

/// Labels (train ids, 255 ignored) coarsened by `factor` with `rule`. factor 1 copies.
std::vector<std::uint8_t> DownsampleLabels(const std::vector<std::uint8_t>& labels,
                                           const GridSpec& grid, int factor, LabelDownscale rule);

/// Occupancy (0/1) coarsened by `factor`: a block is occupied if any voxel of it is.
std::vector<std::uint8_t> DownsampleOccupancy(const std::vector<std::uint8_t>& occupied,
                                              const GridSpec& grid, int factor);

/// The inverse for predictions: each coarse voxel fills its factor^3 fine voxels.
std::vector<std::uint8_t> Upsample(const std::vector<std::uint8_t>& coarse, const GridSpec& fine,
                                   int factor);

}  // namespace occ::train
