#include "occ/labels/RefineDirectory.hpp"

#include <algorithm>
#include <nlohmann/json.hpp>

#include "common/GridJson.hpp"
#include "occ/core/Error.hpp"
#include "occ/core/Version.hpp"
#include "occ/fusion/Fuser.hpp"
#include "occ/io/Files.hpp"
#include "occ/io/VoxelIo.hpp"

namespace occ::labels {

namespace fs = std::filesystem;

namespace {

// The SCPNet quirks kept, by name (empty for the moving mode).
nlohmann::json ScpnetQuirksJson(const RefineConfig& c) {
    nlohmann::json kept = nlohmann::json::array();
    if (c.mode != RefineMode::kScpnet) return kept;
    const bool on[] = {c.scpnet.slab, c.scpnet.exclusive_bounds, c.scpnet.scpnet_grid,
                       c.scpnet.semantic_groups};
    for (std::size_t i = 0; i < ScpnetQuirkNames().size(); ++i) {
        if (on[i]) kept.push_back(ScpnetQuirkNames()[i]);
    }
    return kept;
}

}  // namespace

void CheckRefineInputs(const fs::path& voxel_dir, const io::KittiSequence& seq) {
    if (!seq.HasLabels())
        Fail(io::ShortPath(seq.Dir() / "labels", 2),
             ": missing; refinement finds the moving objects by their point labels and instances");
    const auto [grid, frames] = io::ListVoxelDir(voxel_dir);
    io::CheckVoxelsOfSequence(voxel_dir, seq);
    for (const int f : frames) {
        if (f >= seq.NumScans()) {
            Fail(io::ShortPath(voxel_dir / (io::FrameName(f) + ".label")), ": frame ", f,
                 " but the sequence has ", seq.NumScans(), " scans");
        }
    }
}

RefineRun RefineDirectory(const fs::path& voxel_dir, const io::KittiSequence& seq,
                          const fs::path& out_dir, const RefineConfig& config,
                          const ClassTable& classes, const fusion::FusionConfig& filters) {
    CheckRefineInputs(voxel_dir, seq);
    const auto [grid, frames] = io::ListVoxelDir(voxel_dir);
    io::MakeDirectories(out_dir);
    const std::vector<Eigen::Matrix4f> scpnet_poses =
        config.mode == RefineMode::kScpnet ? ScpnetPoses(seq) : std::vector<Eigen::Matrix4f>{};
    RefineRun run;
    nlohmann::json report_frames = nlohmann::json::array();
    for (const int f : frames) {
        const std::string name = io::FrameName(f);
        VoxelFrame frame = io::ReadVoxelFrame(voxel_dir, name, grid);
        io::CheckVoxelLabels(frame.labels, classes, voxel_dir / (name + ".label"), grid);
        RefineReport r;
        if (config.mode == RefineMode::kScpnet) {
            r = RefineScpnet(frame, seq, f, grid, classes, config, scpnet_poses);
        } else {
            std::vector<fusion::FilteredScan> scans;
            std::vector<Eigen::Matrix4f> transforms;
            for (int t = f; t <= std::min(seq.NumScans() - 1, f + config.mask_scans); ++t) {
                scans.push_back(fusion::FilterScan(seq.Load(t), filters));
                transforms.push_back(fusion::AnchorTransform(seq.Pose(f), seq.Pose(t)));
            }
            std::vector<const fusion::FilteredScan*> ptrs;
            for (const auto& s : scans) ptrs.push_back(&s);
            r = Refine(frame, ptrs, transforms, grid, classes, config);
        }
        r.frame = f;
        io::WriteVoxelFrame(out_dir, name, frame, grid);
        nlohmann::json per_class = nlohmann::json::object();
        for (const auto& [raw, n] : r.per_class) {
            per_class[classes.Raw(raw).name] = n;
            run.per_class[raw] += n;
        }
        report_frames.push_back(
            {{"frame", f}, {"removed", r.removed}, {"boxes", r.boxes}, {"per_class", per_class}});
        run.removed += r.removed;
        run.frames.push_back(r);
    }
    nlohmann::json totals = nlohmann::json::object();
    for (const auto& [raw, n] : run.per_class) totals[classes.Raw(raw).name] = n;
    const nlohmann::json report = {{"tool", ToolString("occnl")},
                                   {"voxels", voxel_dir.string()},
                                   {"sequence", seq.Dir().string()},
                                   {"sequence_id", seq.Identity()},
                                   {"config",
                                    {{"mode", ToString(config.mode)},
                                     {"fill", config.fill_ignore ? "ignore" : "empty"},
                                     {"margin", config.margin},
                                     {"mask_scans", config.mask_scans},
                                     {"scpnet_quirks", ScpnetQuirksJson(config)}}},
                                   {"grid", detail::GridToJson(grid)},
                                   {"removed", run.removed},
                                   {"removed_per_class", totals},
                                   {"frames", report_frames}};
    io::WriteAtomic(out_dir / "refine.json", report.dump(2) + "\n");
    return run;
}

}  // namespace occ::labels
