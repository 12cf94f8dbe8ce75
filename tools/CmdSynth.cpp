// occnl synth: a synthetic sequence in the exact SemanticKITTI layout, with its truth.
#include <cstdio>
#include <memory>

#include "Commands.hpp"
#include "Progress.hpp"
#include "occ/io/ClassTableIo.hpp"
#include "occ/synth/Scenario.hpp"
#include "occ/synth/SequenceWriter.hpp"

namespace occ::cli {

namespace {

struct SynthOptions {
    std::string out_root;
    std::string sequence = "00";
    int scans = 0;  // 0 = the preset's
    std::uint64_t seed = 1;
    std::string preset = "standard";
    int threads = 0;
    bool force = false;
    int points_per_scan = 0;  // 0 = the preset's sensor
    bool save_camera_truth = false;
    bool no_camera = false;
};

void RunSynth(const SynthOptions& opt) {
    synth::SynthConfig config = synth::LoadSynthPreset(opt.preset);
    if (opt.points_per_scan > 0)
        config = synth::WithPointsPerScan(config, opt.seed, opt.points_per_scan);
    if (opt.no_camera) config.camera.enabled = false;
    const int scans = opt.scans > 0 ? opt.scans : config.scans;
    const synth::Scenario scenario(config, opt.seed, scans);
    Progress bar("synth " + opt.sequence, scans);
    synth::SynthWriteOptions write;
    write.sequence = opt.sequence;
    write.threads = opt.threads;
    write.force = opt.force;
    write.save_camera_truth = opt.save_camera_truth;
    const synth::SynthSummary sum = synth::WriteSyntheticSequence(
        opt.out_root, scenario, write, [&](int done) { bar.Update(done); });
    bar.Finish();
    std::printf("wrote %s: %d scans (preset %s, %d firings per revolution, seed %llu) in %.1f s\n",
                sum.sequence_dir.string().c_str(), sum.scans, config.name.c_str(),
                config.lidar.azimuth_steps, static_cast<unsigned long long>(opt.seed), sum.seconds);
    if (sum.images > 0)
        std::printf("images: %d in image_2/ (%d x %d, focal %.1f px)%s\n", sum.images,
                    config.camera.width, config.camera.height, config.camera.focal,
                    opt.save_camera_truth ? ", class and depth buffers in truth/camera/" : "");
    std::printf(
        "points: %lld (%lld..%lld per scan), %d objects with instance ids, %d of them moving\n",
        static_cast<long long>(sum.points), static_cast<long long>(sum.min_points),
        static_cast<long long>(sum.max_points), sum.objects, sum.moving_objects);
    const ClassTable& classes = io::DefaultClassTable();
    const std::map<std::uint16_t, double>& kitti = io::DefaultContentShares();
    std::printf(
        "points per class (share of all points; SemanticKITTI's, the class table's "
        "content):\n");
    std::int64_t moving = 0;
    for (const auto& [raw, n] : sum.points_per_class) {
        const double share = 100.0 * static_cast<double>(n) / static_cast<double>(sum.points);
        const auto k = kitti.find(raw);
        char ref[32] = "";
        if (k != kitti.end()) std::snprintf(ref, sizeof ref, "%8.2f %%", 100.0 * k->second);
        std::printf("  %3u %-22s %10lld  %6.2f %%  %s\n", unsigned{raw},
                    classes.Raw(raw).name.c_str(), static_cast<long long>(n), share, ref);
        if (classes.Raw(raw).moving) moving += n;
    }
    double kitti_moving = 0.0;
    for (const auto& [raw, share] : kitti) kitti_moving += classes.Raw(raw).moving ? share : 0.0;
    std::printf("  moving classes together %17lld  %6.2f %%  %6.2f %%\n",
                static_cast<long long>(moving),
                100.0 * static_cast<double>(moving) / static_cast<double>(sum.points),
                100.0 * kitti_moving);
}

}  // namespace

void RegisterSynth(CLI::App& app) {
    auto opt = std::make_shared<SynthOptions>();
    CLI::App* cmd =
        app.add_subcommand("synth", "Write a synthetic sequence in the SemanticKITTI layout");
    cmd->add_option("OUT_ROOT", opt->out_root, "Dataset root: writes OUT_ROOT/sequences/XX")
        ->required();
    cmd->add_option("--sequence", opt->sequence, "Sequence name")->capture_default_str();
    cmd->add_option("--scans", opt->scans, "Number of scans (default: the preset's)")
        ->check(CLI::Range(1, 100000));
    cmd->add_option("--seed", opt->seed, "World and sensor seed")->capture_default_str();
    cmd->add_option("--preset", opt->preset, "tiny | standard | PATH.yaml")->capture_default_str();
    cmd->add_option("--points-per-scan", opt->points_per_scan,
                    "Scale the sensor's firings per revolution to about this many points per scan "
                    "(e.g. 123000, SemanticKITTI's mean; default: the preset's sensor)")
        ->check(CLI::Range(1000, 10000000));
    cmd->add_option("--threads", opt->threads,
                    "Worker threads (0 = all cores; output is identical)")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    cmd->add_flag("--save-camera-truth", opt->save_camera_truth,
                  "Also write the camera's per-pixel class and depth buffers to truth/camera/");
    cmd->add_flag("--no-camera", opt->no_camera,
                  "Write no image_2/ (as the preset's camera.enabled: false)");
    cmd->add_flag("--force", opt->force,
                  "Replace the sequence directory when it is an earlier occnl synth output "
                  "(truth/scenario.yaml, only synth's own files); nothing else is replaced");
    cmd->footer(
        "Writes velodyne/, labels/, image_2/, poses.txt, calib.txt, times.txt and truth/ (true "
        "object boxes "
        "per scan).\n"
        "Example:\n  occnl synth /tmp/synthkitti --sequence 08 --preset tiny --scans 50 --seed 7");
    cmd->callback([opt] { RunSynth(*opt); });
}

}  // namespace occ::cli
