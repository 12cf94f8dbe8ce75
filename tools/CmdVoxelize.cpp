// occnl voxelize: SemanticKITTI voxel frames (.bin/.label/.invalid/.occluded) from raw scans, with
// the trailing presets of the benchmark.
#include <cstdio>
#include <memory>

#include "ClassesOption.hpp"
#include "Commands.hpp"
#include "OutputOption.hpp"
#include "Progress.hpp"
#include "occ/core/Error.hpp"
#include "occ/fusion/Voxelizer.hpp"
#include "occ/io/ClassTableIo.hpp"
#include "occ/io/Files.hpp"
#include "occ/io/OutputDir.hpp"
#include "occ/viz/PcdExport.hpp"
#include "occ/viz/Plugin.hpp"

namespace occ::cli {

namespace {

struct VoxelizeCliOptions {
    std::string sequence_dir;
    std::string out_dir;
    std::string preset = "mild";
    int past = -1;
    int future = -1;
    std::string frames;
    std::string masks = "official";
    int threads = 0;
    std::string save_cloud;
    bool force = false;
    ClassesOption classes;
};

// "FIRST:LAST" (either side may be empty).
std::pair<int, int> ParseFrames(const std::string& text) {
    if (text.empty()) return {0, -1};
    const auto colon = text.find(':');
    if (colon == std::string::npos)
        throw CLI::ValidationError("--frames", "expected FIRST:LAST, got '" + text + "'");
    try {
        const int first = colon == 0 ? 0 : std::stoi(text.substr(0, colon));
        const int last = colon + 1 == text.size() ? -1 : std::stoi(text.substr(colon + 1));
        if (first < 0 || (last >= 0 && last < first))
            throw CLI::ValidationError("--frames", "empty range '" + text + "'");
        return {first, last};
    } catch (const std::logic_error&) {
        throw CLI::ValidationError("--frames", "expected FIRST:LAST, got '" + text + "'");
    }
}

void RunVoxelize(VoxelizeCliOptions& opt) {
    const io::KittiSequence seq = io::KittiSequence::Open(opt.sequence_dir);
    const ClassTable& classes = opt.classes.Get();
    fusion::FusionConfig config = fusion::TrailingPreset(opt.preset);
    if (opt.past >= 0) config.past = opt.past;
    if (opt.future >= 0) config.future = opt.future;
    config.masks = fusion::ParseMaskMode(opt.masks);
    config.Validate();
    fusion::VoxelizeOptions vo;
    std::tie(vo.first_frame, vo.last_frame) = ParseFrames(opt.frames);
    vo.threads = opt.threads;
    std::unique_ptr<io::StagedOutput> clouds;
    if (!opt.save_cloud.empty()) {
        io::CheckOutsideInputs(opt.save_cloud, {opt.out_dir});
        viz::LoadVizPlugin();  // before any output: the clouds need the PCL plug-in
        clouds = std::make_unique<io::StagedOutput>(
            opt.save_cloud, io::CloudOutput(), std::vector<std::filesystem::path>{opt.sequence_dir},
            opt.force);
        const std::filesystem::path dir = clouds->Dir();
        vo.on_cloud = [dir](int frame, const std::vector<fusion::FusedPoint>& cloud) {
            viz::WriteLabelledPcd(dir / (io::FrameName(frame) + ".pcd"), cloud);
        };
    }
    std::unique_ptr<Progress> bar;
    vo.on_progress = [&](int done, int total) {
        if (!bar) bar = std::make_unique<Progress>("voxelize " + seq.Name(), total);
        bar->Update(done);
    };
    fusion::VoxelizeSummary s;
    WriteStaged(opt.out_dir, io::VoxelizeOutput(), {opt.sequence_dir}, opt.force,
                [&](const std::filesystem::path& dir) {
                    s = fusion::VoxelizeSequence(seq, dir, config, classes, vo);
                    if (clouds) {
                        io::WriteAtomic(clouds->Dir() / io::CloudOutput().record,
                                        "{\"sequence_id\": \"" + seq.Identity() +
                                            "\", \"frames\": " + std::to_string(s.written.size()) +
                                            "}\n");
                        clouds->Commit();
                    }
                });
    if (bar) bar->Finish();
    const double n = static_cast<double>(std::max<std::size_t>(1, s.written.size()));
    std::printf("voxelized %s -> %s: %zu frames written, %zu skipped (no labelled future point)\n",
                seq.Dir().string().c_str(), opt.out_dir.c_str(), s.written.size(),
                s.skipped.size());
    std::printf("preset %s: %s\n", opt.preset.c_str(), config.Describe().c_str());
    std::printf(
        "time %.1f s (%.2f frames/s); per frame %.3f s fusion + %.3f s ray casting (summed over "
        "threads)\n",
        s.seconds, static_cast<double>(s.written.size()) / s.seconds, s.fuse_seconds / n,
        s.cast_seconds / n);
    if (!opt.save_cloud.empty()) std::printf("fused clouds (PCD) in %s\n", opt.save_cloud.c_str());
}

}  // namespace

void RegisterVoxelize(CLI::App& app) {
    auto opt = std::make_shared<VoxelizeCliOptions>();
    CLI::App* cmd = app.add_subcommand(
        "voxelize", "Fuse scans into SemanticKITTI voxel frames (trailing presets)");
    cmd->add_option("SEQUENCE_DIR", opt->sequence_dir,
                    "A sequence directory, e.g. ROOT/sequences/08")
        ->required();
    cmd->add_option("OUT_DIR", opt->out_dir, "Where NNNNNN.{bin,label,invalid,occluded} go")
        ->required();
    cmd->add_option("--preset", opt->preset, "mild | moderate | severe")->capture_default_str();
    cmd->add_option("--past", opt->past, "Scans before the anchor (default: the preset's)")
        ->check(CLI::NonNegativeNumber);
    cmd->add_option("--future", opt->future, "Scans after the anchor (default: the preset's)")
        ->check(CLI::NonNegativeNumber);
    cmd->add_option("--frames", opt->frames, "Anchor scans FIRST:LAST (inclusive; default all)");
    cmd->add_option("--masks", opt->masks, "official (bit-exact) | geometric")
        ->capture_default_str();
    cmd->add_option("--threads", opt->threads,
                    "Worker threads (0 = all cores; output is identical)")
        ->check(CLI::NonNegativeNumber);
    cmd->add_option("--save-cloud", opt->save_cloud,
                    "Also write each frame's fused labelled cloud as PCD here");
    AddForce(cmd, opt->force, "voxelize.json");
    opt->classes.AddTo(cmd);
    cmd->footer(
        "mild reproduces SemanticKITTI's released voxels/ (current + 70 future scans, official "
        "masks).\n"
        "Example:\n  occnl voxelize /data/kitti/sequences/08 /tmp/voxels-08 --preset moderate "
        "--frames 0:500");
    cmd->callback([opt] { RunVoxelize(*opt); });
}

}  // namespace occ::cli
