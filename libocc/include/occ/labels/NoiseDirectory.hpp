#pragma once

#include <filesystem>
#include <vector>

#include "occ/core/ClassTable.hpp"
#include "occ/labels/Noise.hpp"

namespace occ::labels {

/// What NoiseVoxelDirectory did, per frame and in total.
struct NoiseRun {
    std::vector<std::pair<int, NoiseStats>> frames;
    NoiseStats total;
};

/// Applies the noise to every frame NNNNNN.label of a SemanticKITTI voxel directory (voxels/, an
/// `occnl voxelize` or `occnl refine` output): train ids through the evaluation LUT with invalid
/// voxels ignored, noise at `eta`, and back to raw ids (learning_map_inv) for the voxels that
/// changed; every other voxel keeps its raw id. Writes the frames (.label; .invalid, .bin and
/// .occluded copied when present) to `out_dir`, each atomically, plus `noise.json` with the
/// realised rates per frame. `sequence` is the sequence number that keys the randomness.
NoiseRun NoiseVoxelDirectory(const std::filesystem::path& voxel_dir,
                             const std::filesystem::path& out_dir, double eta, std::uint64_t seed,
                             int sequence, const ClassTable& classes);

}  // namespace occ::labels
