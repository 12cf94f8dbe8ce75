#include "occ/labels/Refiner.hpp"

#include <algorithm>
#include <cmath>

#include "occ/core/Error.hpp"

namespace occ::labels {

namespace {}  // namespace

RefineConfig RefineConfig::Defaults(RefineMode mode) {
    RefineConfig c;
    c.mode = mode;
    c.fill_ignore = mode == RefineMode::kScpnet;
    c.mask_scans = mode == RefineMode::kScpnet ? kScpnetFollowingScans : 0;
    return c;
}

RefineReport RefineScpnet(VoxelFrame& frame, const io::KittiSequence& seq, int frame_index,
                          const GridSpec& grid, const ClassTable& classes,
                          const RefineConfig& config, const std::vector<Eigen::Matrix4f>& poses) {
    if (config.margin != 0) Fail("refine: --margin applies to the moving mode, not scpnet");
    if (config.fill_ignore && frame.invalid.size() != frame.labels.size())
        Fail("refine: ignore-filling needs the frame's .invalid mask");
    const std::vector<std::uint8_t> before = CompletionTrainIds(frame.labels, classes);
    std::vector<std::uint8_t> after = before;
    const ScpnetPoints points = poses.empty()
                                    ? ScpnetFusePoints(seq, frame_index, config.mask_scans)
                                    : ScpnetFusePoints(seq, poses, frame_index, config.mask_scans);
    ScpnetRectify(after, points, grid, config.scpnet);
    RefineReport report;
    report.frame = frame_index;
    for (std::size_t v = 0; v < after.size(); ++v) {
        if (after[v] != ClassTable::kIgnore || before[v] == ClassTable::kIgnore) continue;
        ++report.removed;
        ++report.per_class[frame.labels[v]];
        frame.labels[v] = 0;
        if (config.fill_ignore) frame.invalid[v] = 1;
    }
    return report;
}

const char* ToString(RefineMode mode) { return mode == RefineMode::kMoving ? "moving" : "scpnet"; }

RefineMode ParseRefineMode(const std::string& text) {
    if (text == "moving") return RefineMode::kMoving;
    if (text == "scpnet") return RefineMode::kScpnet;
    Fail("unknown refinement mode '", text, "' (moving | scpnet)");
}

std::vector<VoxelBox> InstanceBoxes(const std::vector<const fusion::FilteredScan*>& scans,
                                    const std::vector<Eigen::Matrix4f>& transforms,
                                    const GridSpec& grid, const ClassTable& classes,
                                    const RefineConfig& config) {
    std::map<std::uint32_t, VoxelBox> groups;
    for (std::size_t s = 0; s < scans.size(); ++s) {
        const fusion::FilteredScan& scan = *scans[s];
        for (std::size_t n = 0; n < scan.Size(); ++n) {
            const float* q = &scan.xyz[3 * n];
            const Eigen::Vector4f p = transforms[s] * Eigen::Vector4f(q[0], q[1], q[2], 1.0f);
            const auto v = grid.VoxelOf(p.head<3>());
            if (!v) continue;
            // Grouped by the full point label: one box per moving instance.
            if (!classes.IsMoving(scan.semantic[n])) continue;
            const std::uint32_t key = static_cast<std::uint32_t>(scan.semantic[n]) |
                                      (static_cast<std::uint32_t>(scan.instance[n]) << 16);
            auto [it, fresh] = groups.try_emplace(key, VoxelBox{*v, *v});
            if (!fresh) {
                for (int a = 0; a < 3; ++a) {
                    const auto u = static_cast<std::size_t>(a);
                    it->second.lo[u] = std::min(it->second.lo[u], (*v)[u]);
                    it->second.hi[u] = std::max(it->second.hi[u], (*v)[u]);
                }
            }
        }
    }
    std::vector<VoxelBox> boxes;
    for (auto& [key, box] : groups) {
        for (int a = 0; a < 3; ++a) {
            const auto u = static_cast<std::size_t>(a);
            box.lo[u] = std::max(0, box.lo[u] - config.margin);
            box.hi[u] = std::min(grid.dims[u] - 1, box.hi[u] + config.margin);
        }
        boxes.push_back(box);
    }
    return boxes;
}

RefineReport Refine(VoxelFrame& frame, const std::vector<const fusion::FilteredScan*>& scans,
                    const std::vector<Eigen::Matrix4f>& transforms, const GridSpec& grid,
                    const ClassTable& classes, const RefineConfig& config) {
    if (config.mode != RefineMode::kMoving)
        Fail("refine: the scpnet mode rectifies from the raw scans (labels::RefineScpnet)");
    if (config.margin < 0 || config.mask_scans < 0)
        Fail("refine: margin and mask scans must be >= 0");
    if (frame.labels.size() != static_cast<std::size_t>(grid.NumVoxels())) {
        Fail("refine: ", frame.labels.size(), " labels for the grid ", grid.Describe());
    }
    if (config.fill_ignore && frame.invalid.size() != frame.labels.size()) {
        Fail("refine: ignore-filling needs the frame's .invalid mask");
    }
    const std::vector<VoxelBox> boxes = InstanceBoxes(scans, transforms, grid, classes, config);
    RefineReport report;
    report.boxes = static_cast<int>(boxes.size());
    std::vector<std::uint8_t> dynamic(65536, 0);
    for (const RawClass& c : classes.RawClasses()) dynamic[c.raw] = classes.IsMoving(c.raw) ? 1 : 0;
    for (int i = 0; i < grid.dims[0]; ++i) {
        for (int j = 0; j < grid.dims[1]; ++j) {
            for (int k = 0; k < grid.dims[2]; ++k) {
                const auto v = static_cast<std::size_t>(grid.Linear(i, j, k));
                const std::uint16_t label = frame.labels[v];
                if (dynamic[label] == 0) continue;
                if (std::any_of(boxes.begin(), boxes.end(),
                                [&](const VoxelBox& b) { return b.Contains(i, j, k); })) {
                    continue;
                }
                frame.labels[v] = 0;
                if (config.fill_ignore) frame.invalid[v] = 1;
                ++report.removed;
                ++report.per_class[label];
            }
        }
    }
    return report;
}

}  // namespace occ::labels
