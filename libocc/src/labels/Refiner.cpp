#include "occ/labels/Refiner.hpp"

#include <algorithm>
#include <cmath>

#include "occ/core/Error.hpp"

namespace occ::labels {

namespace {

// SCPNet's dynamic classes, in train ids: car, truck, other-vehicle, person, bicyclist,
// motorcyclist.
bool ScpnetDynamic(const ClassTable& classes, std::uint16_t raw) {
    switch (classes.TrainId(raw)) {
        case 1:
        case 4:
        case 5:
        case 6:
        case 7:
        case 8:
            return raw != 0;
        default:
            return false;
    }
}

bool IsDynamic(const ClassTable& classes, RefineMode mode, std::uint16_t raw) {
    return mode == RefineMode::kMoving ? classes.IsMoving(raw) : ScpnetDynamic(classes, raw);
}

}  // namespace

RefineConfig RefineConfig::Defaults(RefineMode mode) {
    RefineConfig c;
    c.mode = mode;
    c.fill_ignore = mode == RefineMode::kScpnet;
    return c;
}

const char* ToString(RefineMode mode) { return mode == RefineMode::kMoving ? "moving" : "scpnet"; }

RefineMode ParseRefineMode(const std::string& text) {
    if (text == "moving") return RefineMode::kMoving;
    if (text == "scpnet") return RefineMode::kScpnet;
    Fail("unknown refinement mode '", text, "' (moving | scpnet)");
}

std::vector<VoxelBox> InstanceBoxes(const std::vector<const fusion::FilteredScan*>& scans,
                                    const std::vector<Eigen::Matrix4f>& transforms,
                                    const std::vector<std::uint16_t>& labels, const GridSpec& grid,
                                    const ClassTable& classes, const RefineConfig& config) {
    std::map<std::uint32_t, VoxelBox> groups;
    for (std::size_t s = 0; s < scans.size(); ++s) {
        const fusion::FilteredScan& scan = *scans[s];
        for (std::size_t n = 0; n < scan.Size(); ++n) {
            const float* q = &scan.xyz[3 * n];
            const Eigen::Vector4f p = transforms[s] * Eigen::Vector4f(q[0], q[1], q[2], 1.0f);
            const auto v = grid.VoxelOf(p.head<3>());
            if (!v) continue;
            std::uint32_t key = 0;
            if (config.mode == RefineMode::kMoving) {
                // Grouped by the full point label: one box per moving instance.
                if (!classes.IsMoving(scan.semantic[n])) continue;
                key = static_cast<std::uint32_t>(scan.semantic[n]) |
                      (static_cast<std::uint32_t>(scan.instance[n]) << 16);
            } else {
                // SCPNet: a point takes the label of the voxel it falls in; groups by that raw id.
                const std::uint16_t voxel_label = labels[static_cast<std::size_t>(grid.Linear(*v))];
                if (!ScpnetDynamic(classes, voxel_label)) continue;
                key = voxel_label;
            }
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
    if (config.margin < 0 || config.mask_scans < 0)
        Fail("refine: margin and mask scans must be >= 0");
    if (frame.labels.size() != static_cast<std::size_t>(grid.NumVoxels())) {
        Fail("refine: ", frame.labels.size(), " labels for the grid ", grid.Describe());
    }
    if (config.fill_ignore && frame.invalid.size() != frame.labels.size()) {
        Fail("refine: ignore-filling needs the frame's .invalid mask");
    }
    const std::vector<VoxelBox> boxes =
        InstanceBoxes(scans, transforms, frame.labels, grid, classes, config);
    RefineReport report;
    report.boxes = static_cast<int>(boxes.size());
    std::vector<std::uint8_t> dynamic(65536, 0);
    for (const RawClass& c : classes.RawClasses())
        dynamic[c.raw] = IsDynamic(classes, config.mode, c.raw) ? 1 : 0;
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
