// occnl refine: remove the trails of moving objects from voxel labels (SCPNet-style refinement).
#include <cstdio>
#include <memory>

#include "ClassesOption.hpp"
#include "Commands.hpp"
#include "OutputOption.hpp"
#include "occ/core/Error.hpp"
#include "occ/fusion/VoxelRelease.hpp"
#include "occ/io/ClassTableIo.hpp"
#include "occ/labels/RefineDirectory.hpp"

namespace occ::cli {

namespace {

struct RefineCliOptions {
    std::string voxel_dir;
    std::string sequence_dir;
    std::string out_dir;
    std::string mode = "moving";
    int fill = -1;
    int margin = 0;
    int mask_scans = -1;
    std::vector<std::string> scpnet_off;
    bool force = false;
    bool allow_shifted_voxels = false;
    ClassesOption classes;
};

void RunRefine(RefineCliOptions& opt) {
    if (opt.fill != -1 && opt.fill != 0 && opt.fill != 255)
        throw CLI::ValidationError("--fill", "must be 0 or 255, got " + std::to_string(opt.fill));
    const io::KittiSequence seq = io::KittiSequence::Open(opt.sequence_dir);
    const ClassTable& classes = opt.classes.Get();
    labels::RefineConfig config = labels::RefineConfig::Defaults(labels::ParseRefineMode(opt.mode));
    if (opt.fill == 0) config.fill_ignore = false;
    if (opt.fill == 255) config.fill_ignore = true;
    config.margin = opt.margin;
    if (opt.mask_scans >= 0) config.mask_scans = opt.mask_scans;
    if (!opt.scpnet_off.empty()) {
        if (config.mode != labels::RefineMode::kScpnet)
            throw CLI::ValidationError("--scpnet-off", "applies to --mode scpnet");
        config.scpnet = labels::ScpnetQuirksWithout(opt.scpnet_off);
    }
    // The refinement's own checks first, then the voxel release (it reads the same files).
    labels::CheckRefineInputs(opt.voxel_dir, seq);
    fusion::RefuseShiftedVoxels(seq, opt.voxel_dir, opt.allow_shifted_voxels);
    labels::RefineRun run;
    WriteStaged(opt.out_dir, io::RefineOutput(), {opt.voxel_dir, opt.sequence_dir}, opt.force,
                [&](const std::filesystem::path& dir) {
                    run = labels::RefineDirectory(opt.voxel_dir, seq, dir, config, classes);
                });
    std::printf("refined %zu frames (%s, fill %s, margin %d, mask scans %d): %lld voxels removed\n",
                run.frames.size(), labels::ToString(config.mode),
                config.fill_ignore ? "255 (ignore)" : "0 (empty)", config.margin, config.mask_scans,
                static_cast<long long>(run.removed));
    for (const auto& [raw, n] : run.per_class) {
        std::printf("  %3u %-22s %10lld\n", unsigned{raw}, classes.Raw(raw).name.c_str(),
                    static_cast<long long>(n));
    }
    std::printf("report: %s/refine.json\n", opt.out_dir.c_str());
}

}  // namespace

void RegisterRefine(CLI::App& app) {
    auto opt = std::make_shared<RefineCliOptions>();
    CLI::App* cmd = app.add_subcommand("refine", "Remove moving-object trails from voxel labels");
    cmd->add_option("VOXEL_DIR", opt->voxel_dir,
                    "voxels/ of a sequence, or an `occnl voxelize` output")
        ->required();
    cmd->add_option("SEQUENCE_DIR", opt->sequence_dir, "The sequence the voxels were made from")
        ->required();
    cmd->add_option("OUT_DIR", opt->out_dir, "Where the refined frames and refine.json go")
        ->required();
    cmd->add_option("--mode", opt->mode, "moving (raw 252-259, per instance) | scpnet")
        ->capture_default_str();
    cmd->add_option("--fill", opt->fill,
                    "0: removed voxels become empty; 255: ignored (default: 0 moving, 255 scpnet)");
    cmd->add_option("--margin", opt->margin, "Voxels added around each instance box")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    cmd->add_option("--mask-scans", opt->mask_scans,
                    "Following scans that also build the instance mask (default: 0 moving, 4 "
                    "scpnet)")
        ->check(CLI::NonNegativeNumber);
    cmd->add_option("--scpnet-off", opt->scpnet_off,
                    "scpnet: switch these quirks of the released code off (slab, "
                    "exclusive-bounds, scpnet-grid, semantic-groups)")
        ->delimiter(',')
        ->check(CLI::IsMember(labels::ScpnetQuirkNames()));
    AddForce(cmd, opt->force, "refine.json");
    AddAllowShifted(cmd, opt->allow_shifted_voxels);
    opt->classes.AddTo(cmd);
    cmd->footer(
        "A voxel with a dynamic label outside every box of the current scan's instances is "
        "removed.\n"
        "Ignored voxels are written as label 0 with the .invalid bit set (255 is a raw class id).\n"
        "Example:\n  occnl refine /data/kitti/sequences/08/voxels /data/kitti/sequences/08 "
        "/tmp/refined-08");
    cmd->callback([opt] { RunRefine(*opt); });
}

}  // namespace occ::cli
