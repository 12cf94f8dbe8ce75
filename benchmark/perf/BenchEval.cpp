// bench_eval: scoring a submission of full-size frames (256 x 256 x 32) from files, the streaming
// evaluator on 1 and 2 threads against the naive single-threaded reference (evaluate_completion.py
// transcribed), measured in the same run on the same files (read from the page cache after a
// warm-up pass).
//   bench_eval [--frames 815] [--reference-frames 40] [--dir DIR] [--keep]
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <string>

#include "BenchTimer.hpp"
#include "StreetFrames.hpp"
#include "occ/eval/Evaluator.hpp"
#include "occ/eval/Reference.hpp"
#include "occ/io/ClassTableIo.hpp"
#include "occ/io/Files.hpp"
#include "occ/io/VoxelIo.hpp"

namespace fs = std::filesystem;

int main(int argc, char** argv) {
    int frames = 815;
    int ref_frames = 40;
    fs::path dir = fs::temp_directory_path() / ("occnl-bench-eval-" + std::to_string(::getpid()));
    bool keep = false;
    for (int i = 1; i < argc; ++i) {
        if (std::strcmp(argv[i], "--frames") == 0 && i + 1 < argc)
            frames = std::stoi(argv[++i]);
        else if (std::strcmp(argv[i], "--reference-frames") == 0 && i + 1 < argc)
            ref_frames = std::stoi(argv[++i]);
        else if (std::strcmp(argv[i], "--dir") == 0 && i + 1 < argc)
            dir = argv[++i];
        else if (std::strcmp(argv[i], "--keep") == 0)
            keep = true;
    }
    ref_frames = std::min(ref_frames, frames);
    const occ::GridSpec grid = occ::GridSpec::SemanticKitti();
    const occ::ClassTable& classes = occ::io::DefaultClassTable();
    const fs::path gt_dir = dir / "kitti/sequences/08/voxels";
    const fs::path pred_dir = dir / "pred/sequences/08/predictions";
    fs::create_directories(gt_dir);
    fs::create_directories(pred_dir);
    std::printf("writing %d frames of %s to %s ...\n", frames, grid.Describe().c_str(),
                dir.c_str());
    std::fflush(stdout);
    std::vector<std::uint16_t> gt, pred;
    std::vector<std::uint8_t> invalid;
    for (int f = 0; f < frames; ++f) {
        occ::bench::MakeStreetFrame(f, grid, gt, invalid, pred);
        const std::string name = occ::io::FrameName(5 * f);
        occ::io::WriteVoxelLabels(gt_dir / (name + ".label"), gt, grid);
        occ::io::WriteVoxelBits(gt_dir / (name + ".invalid"), invalid, grid);
        occ::io::WriteVoxelLabels(pred_dir / (name + ".label"), pred, grid);
    }
    const auto truth = occ::eval::OpenDatasetVoxels(dir / "kitti", {"08"}, classes);
    const double voxels = static_cast<double>(grid.NumVoxels()) * frames;
    occ::eval::EvalReport report;
    const auto fast = [&](int threads) {
        occ::eval::EvalOptions opt;
        opt.threads = threads;
        return occ::bench::MedianSeconds(
            3, [&] { report = occ::eval::Evaluate(*truth, dir / "pred", classes, opt); });
    };
    fast(2);  // warm-up: the files into the page cache
    const double t1 = fast(1);
    const double t2 = fast(2);
    std::vector<std::pair<fs::path, fs::path>> pairs;
    for (int f = 0; f < ref_frames; ++f) {
        const std::string name = occ::io::FrameName(5 * f) + ".label";
        pairs.emplace_back(gt_dir / name, pred_dir / name);
    }
    occ::eval::ConfusionMatrix ref_conf;
    const double tref = occ::bench::MedianSeconds(
        1, [&] { ref_conf = occ::eval::reference::EvaluatePairs(pairs, grid, classes); });
    const double ref_per_frame = tref / ref_frames;
    std::printf(
        "%d frames, %.2f G voxels, %.1f %% evaluated; mIoU %.2f %%, completion IoU %.2f %%\n",
        frames, voxels * 1e-9, 100.0 * static_cast<double>(report.scores.evaluated) / voxels,
        100.0 * report.scores.iou_mean, 100.0 * report.scores.iou_completion);
    std::printf(
        "naive reference, 1 thread: %8.1f ms/frame  %7.1f M voxels/s  (%d frames; %.1f s "
        "for all %d)\n",
        1e3 * ref_per_frame, static_cast<double>(grid.NumVoxels()) / ref_per_frame * 1e-6,
        ref_frames, ref_per_frame * frames, frames);
    for (const auto& [threads, t] : {std::pair<int, double>{1, t1}, {2, t2}}) {
        std::printf(
            "evaluator, %d thread%s:     %8.2f s  %5.2f ms/frame  %7.1f M voxels/s  %6.1fx "
            "the reference\n",
            threads, threads == 1 ? " " : "s", t, 1e3 * t / frames, voxels / t * 1e-6,
            ref_per_frame * frames / t);
    }
    if (!keep) fs::remove_all(dir);
    return 0;
}
