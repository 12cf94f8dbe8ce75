#pragma once

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "occ/core/ClassTable.hpp"
#include "occ/fusion/Fuser.hpp"
#include "occ/fusion/FusionConfig.hpp"
#include "occ/fusion/RayCaster.hpp"
#include "occ/fusion/ScanStore.hpp"
#include "occ/fusion/ScanWindow.hpp"
#include "occ/io/KittiSequence.hpp"
#include "occ/io/VoxelIo.hpp"

namespace occ::fusion {

/// One voxel frame and what it took to make it.
struct FrameResult {
    int frame = 0;
    VoxelFrame voxels;              ///< the four SemanticKITTI voxel arrays (raw ids)
    std::int64_t fused_points = 0;  ///< label points that fell inside the grid
    std::int64_t input_points = 0;  ///< points of the anchor scan inside the grid
    std::int64_t dilated = 0;       ///< voxels labelled by the dilation (severe)
    std::int64_t casts = 0;         ///< rays traversed
    std::int64_t steps = 0;         ///< voxel steps of those rays
    int origins = 0;            ///< sensor positions that cast invalid rays (the current one too)
    double fuse_seconds = 0.0;  ///< loading (first use), transforming and voting
    double cast_seconds = 0.0;  ///< ray casting
    std::vector<FusedPoint> cloud;  ///< fused points (only when asked for)
};

/// Voxelizes the frame anchored at scan `frame`: fuses its window into labels, casts the masks,
/// dilates (severe). Returns nullopt when the official voxelizer would skip the frame (no point of
/// its future scans has a label > 0). Scans come from `store`; thread-safe for distinct frames.
std::optional<FrameResult> VoxelizeFrame(const io::KittiSequence& sequence, ScanStore& store,
                                         int frame, const FusionConfig& config,
                                         const ClassTable& classes, bool want_cloud = false);

/// `steps` steps of 6-connected dilation of the dynamic (moving) voxels into empty neighbours,
/// as the `severe` preset does after the masks: dilated voxels become occluded and valid. Returns
/// the voxels labelled.
std::int64_t DilateFrame(VoxelFrame& voxels, const GridSpec& grid, const ClassTable& classes,
                         int steps);

/// Options of a sequence run.
struct VoxelizeOptions {
    int first_frame = 0;  ///< first anchor scan (inclusive)
    int last_frame = -1;  ///< last anchor scan (inclusive; -1 = the last scan)
    int threads = 0;      ///< 0 = all cores; output does not depend on it
    /// Called with each frame's fused cloud (from one thread at a time), e.g. to write a PCD.
    std::function<void(int frame, const std::vector<FusedPoint>&)> on_cloud;
    /// Called after each frame (from one thread at a time) with the frames done so far.
    std::function<void(int done, int total)> on_progress;
};

/// What a sequence run made.
struct VoxelizeSummary {
    std::vector<int> written;  ///< frames written
    std::vector<int> skipped;  ///< frames the official rule skips (no labelled future point)
    double seconds = 0.0;
    double fuse_seconds = 0.0;  ///< summed over frames (threads overlap)
    double cast_seconds = 0.0;
    std::int64_t fused_points = 0;
    std::size_t peak_cached_scans = 0;
};

/// Voxelizes every voxel frame of a sequence (scans 0, stride, ...) into `out_dir` as
/// NNNNNN.{bin,label,invalid,occluded} (each written atomically) plus `voxelize.json` recording the
/// configuration, grid, tool version and frames. Scans are streamed through a sliding window.
VoxelizeSummary VoxelizeSequence(const io::KittiSequence& sequence,
                                 const std::filesystem::path& out_dir, const FusionConfig& config,
                                 const ClassTable& classes, const VoxelizeOptions& options = {});

}  // namespace occ::fusion
