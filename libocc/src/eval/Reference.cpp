// The naive reference of the official metric: evaluate_completion.py step by step (load, remap,
// mask, np.add.at), without the fast path's buffers, blocks or threads.
#include "occ/eval/Reference.hpp"

#include "occ/core/Error.hpp"
#include "occ/io/Files.hpp"
#include "occ/io/VoxelIo.hpp"

namespace occ::eval::reference {

ConfusionMatrix EvaluatePairs(
    const std::vector<std::pair<std::filesystem::path, std::filesystem::path>>& pairs,
    const GridSpec& grid, const ClassTable& classes) {
    // remap_lut: learning_map, then 0 -> 255 except raw 0 (semantic-kitti-api).
    std::vector<int> lut(65536, 255);
    for (const RawClass& rc : classes.RawClasses()) lut[rc.raw] = rc.train == 0 ? 255 : rc.train;
    lut[0] = 0;
    ConfusionMatrix conf;
    for (const auto& [gt_path, pred_path] : pairs) {
        const std::vector<std::uint16_t> pred = io::ReadVoxelLabels(pred_path, grid);
        // remap_lut is max(learning_map) + 100 long: a larger value is an IndexError.
        for (std::size_t v = 0; v < pred.size(); ++v) {
            if (!classes.IsKnown(pred[v]))
                Fail(io::ShortPath(pred_path), ": value ", pred[v], " at voxel ", v,
                     " is not a raw id");
        }
        const std::vector<std::uint16_t> target = io::ReadVoxelLabels(gt_path, grid);
        std::filesystem::path invalid_path = gt_path;
        invalid_path.replace_extension(".invalid");
        const std::vector<std::uint8_t> invalid = io::ReadVoxelBits(invalid_path, grid);
        std::vector<int> p(pred.size());
        std::vector<int> g(target.size());
        for (std::size_t v = 0; v < pred.size(); ++v) p[v] = lut[pred[v]];
        for (std::size_t v = 0; v < target.size(); ++v) g[v] = lut[target[v]];
        for (std::size_t v = 0; v < g.size(); ++v) {
            const bool mask = g[v] != 255 && invalid[v] != 1;
            if (!mask) continue;
            if (p[v] < 0 || p[v] >= kNumClasses) {
                Fail(io::ShortPath(pred_path), ": value ", pred[v], " at voxel ", v,
                     " indexes outside the confusion matrix");
            }
            conf.Add(p[v], g[v]);
        }
    }
    return conf;
}

}  // namespace occ::eval::reference
