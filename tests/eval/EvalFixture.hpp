#pragma once

// A tiny dataset with voxel ground truth and a submission, in the SemanticKITTI layouts, on an
// 8 x 8 x 4 grid recorded in voxelize.json.
#include <random>
#include <string>
#include <vector>

#include "TestUtil.hpp"
#include "occ/core/GridSpec.hpp"
#include "occ/io/Files.hpp"
#include "occ/io/VoxelIo.hpp"

namespace occ::test {

inline GridSpec TinyEvalGrid() {
    GridSpec g;
    g.dims = {8, 8, 4};
    return g;
}

inline fs::path GtDir(const fs::path& root, const std::string& seq) {
    return root / "sequences" / seq / "voxels";
}
inline fs::path PredDir(const fs::path& pred, const std::string& seq) {
    return pred / "sequences" / seq / "predictions";
}

/// Writes ground truth for `frames` of `seq` under root and predictions under pred (seeded).
inline void WriteEvalSequence(const fs::path& root, const fs::path& pred, const std::string& seq,
                              const std::vector<int>& frames, unsigned seed,
                              const GridSpec& grid = TinyEvalGrid()) {
    const auto n = static_cast<std::size_t>(grid.NumVoxels());
    fs::create_directories(GtDir(root, seq));
    fs::create_directories(PredDir(pred, seq));
    WriteText(GtDir(root, seq) / "voxelize.json",
              "{\"grid\": {\"origin\": [0, -25.6, -2], \"voxel_size\": 0.2, \"dims\": [" +
                  std::to_string(grid.dims[0]) + ", " + std::to_string(grid.dims[1]) + ", " +
                  std::to_string(grid.dims[2]) + "]}}\n");
    std::mt19937 rng(seed);
    // Ground truth may hold ignored raw ids (1 outlier, 52, 99); predictions only classes.
    const std::vector<std::uint16_t> gt_values = {0,  0,  0,   0,   10, 40, 44, 48, 50, 70,
                                                  72, 81, 252, 254, 1,  52, 99, 30, 11, 15};
    const std::vector<std::uint16_t> pred_values = {0,  0,   0,  10, 40, 48, 50, 70, 72, 80,
                                                    81, 252, 31, 18, 20, 49, 51, 71, 13, 16};
    for (const int f : frames) {
        std::vector<std::uint16_t> gt(n), p(n);
        std::vector<std::uint8_t> invalid(n);
        for (std::size_t v = 0; v < n; ++v) {
            gt[v] = gt_values[rng() % gt_values.size()];
            p[v] = rng() % 3 == 0 ? gt[v] : pred_values[rng() % pred_values.size()];
            if (p[v] == 1 || p[v] == 52 || p[v] == 99) p[v] = 0;
            invalid[v] = rng() % 5 == 0 ? 1 : 0;
        }
        const std::string name = io::FrameName(f);
        io::WriteVoxelLabels(GtDir(root, seq) / (name + ".label"), gt, grid);
        io::WriteVoxelBits(GtDir(root, seq) / (name + ".invalid"), invalid, grid);
        io::WriteVoxelLabels(PredDir(pred, seq) / (name + ".label"), p, grid);
    }
}

}  // namespace occ::test
