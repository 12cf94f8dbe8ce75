// occnl info: what a SemanticKITTI sequence directory holds, and (with --check) a full validation
// of every scan and label file.
#include <cstdio>
#include <memory>

#include "ClassesOption.hpp"
#include "Commands.hpp"
#include "Progress.hpp"
#include "occ/io/ClassTableIo.hpp"
#include "occ/io/Files.hpp"
#include "occ/io/KittiSequence.hpp"

namespace occ::cli {

namespace {

struct InfoOptions {
    std::string sequence_dir;
    bool check = false;
    ClassesOption classes;
};

void RunInfo(InfoOptions& opt) {
    const io::KittiSequence seq = io::KittiSequence::Open(opt.sequence_dir);
    const ClassTable& classes = opt.classes.Get();
    double path_length = 0.0;
    for (int s = 1; s < seq.NumScans(); ++s) {
        path_length += (seq.Pose(s).block<3, 1>(0, 3) - seq.Pose(s - 1).block<3, 1>(0, 3)).norm();
    }
    std::printf("sequence      %s (%s)\n", seq.Name().c_str(), seq.Dir().string().c_str());
    std::printf("scans         %d\n", seq.NumScans());
    std::printf("voxel frames  %zu (every 5th scan from 0)\n", seq.VoxelFrames().size());
    std::printf("point labels  %s\n", seq.HasLabels() ? "yes" : "no (unlabelled split)");
    std::printf("times         %s\n", seq.HasTimes() ? "yes" : "no");
    std::printf("trajectory    %.1f m\n", path_length);
    std::error_code ec;
    std::printf("voxels/       %s\n",
                std::filesystem::is_directory(seq.Dir() / "voxels", ec) ? "present" : "absent");
    if (!opt.check) return;

    long long points = 0;
    std::vector<long long> per_class(65536, 0);
    Progress bar("checking", seq.NumScans());
    for (int s = 0; s < seq.NumScans(); ++s) {
        const io::LabeledScan scan = seq.Load(s);
        points += scan.points.rows();
        if (seq.HasLabels()) {
            io::CheckPointLabels(scan.labels, classes, seq.LabelPath(s));
            for (std::uint32_t l : scan.labels) ++per_class[SemanticOf(l)];
        }
        bar.Update(s + 1);
    }
    bar.Finish();
    std::printf("points        %lld (%.0f per scan)\n", points,
                static_cast<double>(points) / seq.NumScans());
    if (seq.HasLabels()) {
        std::printf("labels by raw class:\n");
        for (const RawClass& c : classes.RawClasses()) {
            if (per_class[c.raw] == 0) continue;
            std::printf(
                "  %3u %-22s %12lld  %6.2f %%\n", unsigned{c.raw}, c.name.c_str(), per_class[c.raw],
                100.0 * static_cast<double>(per_class[c.raw]) / static_cast<double>(points));
        }
    }
    std::printf("check         ok: every scan and label file is valid\n");
}

}  // namespace

void RegisterInfo(CLI::App& app) {
    auto opt = std::make_shared<InfoOptions>();
    CLI::App* cmd = app.add_subcommand("info", "Summarise (and with --check validate) a sequence");
    cmd->add_option("SEQUENCE_DIR", opt->sequence_dir,
                    "A sequence directory, e.g. ROOT/sequences/08")
        ->required();
    cmd->add_flag("--check", opt->check, "Read every scan and label file and validate it");
    opt->classes.AddTo(cmd);
    cmd->footer("Example:\n  occnl info /data/kitti/dataset/sequences/08 --check");
    cmd->callback([opt] { RunInfo(*opt); });
}

}  // namespace occ::cli
