#pragma once

// ProtoOcc's view transform (shared/spec/protoocc.md; LSS as in BEVDet): every feature-map pixel
// of the augmented image is lifted along its ray to the depth bins, weighted by its predicted
// depth distribution, and splatted (sum pooling, bev_pool = index_add over a flattened voxel
// index) into the voxel grid.
#include <torch/torch.h>

#include "occ/camera/Augment.hpp"
#include "occ/core/GridSpec.hpp"

namespace occ::train {

/// The frustum's points in the velodyne frame after BDA, [B, D, h, w, 3] float64: point (k, i, j)
/// is feature pixel (i, j) of an h x w map over the W x H augmented image (pixel coordinates
/// u = j (W - 1) / (w - 1), v = i (H - 1) / (h - 1), as BEVDet's linspace) at depth
/// d_k = d_min + k step. Inverse of the camera pipeline: undo post_rot / post_tran, scale by d,
/// the inverse of P2 (its 4th column included), inv(Tr), then bda. Inputs as CameraBatch holds
/// them: p2 [B, 3, 4], lidar2cam [B, 4, 4], post_rot [B, 3, 3], post_tran [B, 3], bda [B, 4, 4].
torch::Tensor FrustumGeometry(const torch::Tensor& p2, const torch::Tensor& lidar2cam,
                              const torch::Tensor& post_rot, const torch::Tensor& post_tran,
                              const torch::Tensor& bda, int image_w, int image_h, int feat_w,
                              int feat_h, const camera::DepthBins& bins);

/// How a point's voxel index is taken from (p - origin) / voxel_size.
enum class VoxelIndexRule {
    /// Truncation toward zero, as the released voxel_pooling (`.long()`): voxel 0 of each axis
    /// also gathers the points up to one voxel below the grid (on SemanticKITTI, z in (-2.4, -2)
    /// m and y in (-26, -25.6) m).
    kTruncate,
    kFloor,  ///< the voxel that holds the point
};

/// Sum pooling of depth [B, D, h, w] (probabilities) times context [B, C, h, w] at the voxels of
/// `grid` given by the points `geometry` [B, D, h, w, 3] and `rule`; points whose index is outside
/// the grid are dropped. [B, C, X, Y, Z] in context's dtype. Differentiable in depth and context
/// (index_add_).
torch::Tensor SplatToVoxels(const torch::Tensor& depth, const torch::Tensor& context,
                            const torch::Tensor& geometry, const GridSpec& grid,
                            VoxelIndexRule rule = VoxelIndexRule::kTruncate);

}  // namespace occ::train
