#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "occ/core/GridSpec.hpp"
#include "occ/fusion/ScanStore.hpp"

namespace occ::fusion {

/// The fused label grid of one frame, in file order (GridSpec::Linear).
struct FusedGrid {
    std::vector<std::uint16_t> labels;  ///< plurality raw semantic id (0 where no point fell)
    std::vector<std::uint8_t>
        occupied;             ///< 1 where at least one point fell (an occluder, even if 0)
    std::int64_t points = 0;  ///< points that fell inside the grid
};

/// A fused point in the anchor frame with its full SemanticKITTI label (for PCD export).
struct FusedPoint {
    float x = 0, y = 0, z = 0;
    std::uint32_t label = 0;  ///< raw semantic id | instance id << 16
};

/// inv(T_anchor) * T_scan in float32, as the official voxelizer computes it: maps scan points into
/// the anchor's velodyne frame.
Eigen::Matrix4f AnchorTransform(const Eigen::Matrix4f& anchor_pose,
                                const Eigen::Matrix4f& scan_pose);

/// Fuses filtered scans (each with its anchor transform) into a label grid: every point inside the
/// grid votes for its raw semantic id; the plurality wins, ties go to the lowest raw id (official
/// std::map order with a strict comparison). One point makes a voxel occupied. When `cloud` is
/// given, the points that fell inside the grid are appended to it. Not thread-safe on `cloud`.
FusedGrid Fuse(const std::vector<const FilteredScan*>& scans,
               const std::vector<Eigen::Matrix4f>& transforms, const GridSpec& grid,
               std::vector<FusedPoint>* cloud = nullptr);

/// One step of 6-connected dilation of the dynamic voxels (`is_dynamic(raw)`) into neighbouring
/// voxels labelled 0: such a voxel takes the most frequent dynamic label among its 6 neighbours,
/// ties to the lowest raw id. Returns the linear indices of the voxels it labelled.
std::vector<std::int64_t> DilateDynamic(std::vector<std::uint16_t>& labels, const GridSpec& grid,
                                        const std::vector<std::uint8_t>& is_dynamic);

namespace reference {

/// The naive reference of Fuse: one std::map histogram per voxel, as the official VoxelGrid. The
/// baseline of the benchmarks.
FusedGrid FuseOfficial(const std::vector<const FilteredScan*>& scans,
                       const std::vector<Eigen::Matrix4f>& transforms, const GridSpec& grid);

}  // namespace reference

}  // namespace occ::fusion
