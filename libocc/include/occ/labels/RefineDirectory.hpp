#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <vector>

#include "occ/labels/Refiner.hpp"

namespace occ::labels {

/// What a directory refinement did.
struct RefineRun {
    std::vector<RefineReport> frames;
    std::int64_t removed = 0;
    std::map<std::uint16_t, std::int64_t> per_class;
};

/// The checks RefineDirectory makes before it writes anything: `sequence` has point labels,
/// `voxel_dir` was made from it, and every frame has its scan. Throws occ::Error naming the
/// problem.
void CheckRefineInputs(const std::filesystem::path& voxel_dir, const io::KittiSequence& sequence);

/// Refines every frame NNNNNN.label of `voxel_dir` (a SemanticKITTI `voxels/` directory or an
/// `occnl voxelize` output) with the scans of `sequence`, writing the four files of each frame to
/// `out_dir` (labels refined, `.invalid` updated when filling ignore, `.bin` and `.occluded`
/// copied) and `refine.json` (configuration and removed voxels per frame and class). The grid is
/// that of io::GridOfVoxelDir(voxel_dir). Each file is written
/// atomically.
RefineRun RefineDirectory(const std::filesystem::path& voxel_dir, const io::KittiSequence& sequence,
                          const std::filesystem::path& out_dir, const RefineConfig& config,
                          const ClassTable& classes, const fusion::FusionConfig& filters = {});

}  // namespace occ::labels
