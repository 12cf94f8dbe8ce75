// bench_voxelize_command: `occnl voxelize --preset mild` on frames 0, 5, 10, 15 of a generated
// sequence, as a user runs it (one process per run: start-up, reading 86 scans, fusion, ray
// casting, writing), at several densities (points per scan), against the naive single-threaded
// path of the official voxelizer (std::map votes, ray casting with the official per-pass cache,
// reference:: in libocc/fusion) on the same frames in the same run. The reference is timed on
// fusion and ray casting only, not on reading the scans, so the ratio is a lower bound.
//   bench_voxelize_command [--points 60000,123000] [--frames 4] [--reference-frames 1]
//                          [--runs 3] [--threads 2] [--keep]
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

#include "BenchTimer.hpp"
#include "occ/fusion/Voxelizer.hpp"
#include "occ/synth/Scenario.hpp"
#include "occ/synth/SequenceWriter.hpp"

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
}

// Seconds per frame of the naive official path (fusion + ray casting) on `frames`.
double Reference(const occ::io::KittiSequence& seq, const occ::fusion::FusionConfig& c,
                 const std::vector<int>& frames) {
    occ::fusion::ScanStore store(seq, c);
    double seconds = 0;
    for (const int f : frames) {
        const occ::fusion::ScanWindow w =
            occ::fusion::MakeWindow(f, seq.NumScans(), c.past, c.future);
        std::vector<std::shared_ptr<const occ::fusion::FilteredScan>> held;
        std::vector<const occ::fusion::FilteredScan*> scans;
        std::vector<Eigen::Matrix4f> transforms;
        for (const int t : w.LabelScans()) {
            held.push_back(store.Get(t));
            scans.push_back(held.back().get());
            transforms.push_back(occ::fusion::AnchorTransform(seq.Pose(f), seq.Pose(t)));
        }
        std::vector<Eigen::Vector3f> origins;
        for (const int t : w.OriginScans())
            origins.push_back(
                occ::fusion::AnchorTransform(seq.Pose(f), seq.Pose(t)).col(3).head<3>());
        const auto t0 = Clock::now();
        const occ::fusion::FusedGrid fused =
            occ::fusion::reference::FuseOfficial(scans, transforms, c.grid);
        occ::fusion::reference::FuseOfficial({scans.front()}, {transforms.front()}, c.grid);
        occ::fusion::reference::ComputeMasksOfficial(fused.occupied, c.grid, origins);
        seconds += Since(t0);
    }
    return seconds / static_cast<double>(frames.size());
}

}  // namespace

int main(int argc, char** argv) {
    std::vector<int> densities = {60000, 123000};
    int frames = 4, ref_frames = 1, runs = 3, threads = 2;
    bool keep = false;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        const bool has = i + 1 < argc;
        if (a == "--points" && has) {
            densities.clear();
            std::stringstream list(argv[++i]);
            for (std::string item; std::getline(list, item, ',');)
                densities.push_back(std::stoi(item));
        } else if (a == "--frames" && has) {
            frames = std::max(1, std::stoi(argv[++i]));
        } else if (a == "--reference-frames" && has) {
            ref_frames = std::max(1, std::stoi(argv[++i]));
        } else if (a == "--runs" && has) {
            runs = std::max(1, std::stoi(argv[++i]));
        } else if (a == "--threads" && has) {
            threads = std::max(1, std::stoi(argv[++i]));
        } else if (a == "--keep") {
            keep = true;
        } else {
            std::fprintf(stderr,
                         "usage: bench_voxelize_command [--points 60000,123000] [--frames 4] "
                         "[--reference-frames 1] [--runs 3] [--threads 2] [--keep]\n");
            return 2;
        }
    }
    const fs::path root =
        fs::temp_directory_path() / ("occnl-bench-vc-" + std::to_string(::getpid()));
    const occ::fusion::FusionConfig mild = occ::fusion::TrailingPreset("mild");
    const int last = 5 * (frames - 1);
    const int scans = last + mild.future + 1;
    std::printf(
        "occnl voxelize --preset mild --frames 0:%d --threads %d (%d frames), whole "
        "process, %d runs; CPU %s\n",
        last, threads, frames, runs, occ::bench::CpuModel().c_str());
    std::printf(
        "reference: the official algorithm's naive path, 1 thread, fusion + ray casting "
        "of %d frame(s), reading excluded, median of %d runs\n\n",
        ref_frames, std::min(runs, 3));
    std::printf("%-26s %28s %14s %8s\n", "sequence", "command s/frame (med min-max)",
                "reference s/fr", "ratio");
    int failed = 0;
    for (const int points : densities) {
        const fs::path dataset = root / ("p" + std::to_string(points));
        occ::synth::SynthConfig config = occ::synth::LoadSynthPreset("dense-traffic");
        if (points > 0) config = occ::synth::WithPointsPerScan(config, 1, points);
        config.camera.enabled = false;  // the voxelizer reads no images
        const occ::synth::Scenario sc(config, 1, scans);
        occ::synth::SynthWriteOptions w;
        const occ::synth::SynthSummary sum = occ::synth::WriteSyntheticSequence(dataset, sc, w);
        const fs::path seq_dir = dataset / "sequences/00";
        std::vector<double> wall;
        for (int r = 0; r < runs; ++r) {
            const fs::path out = root / ("vox-" + std::to_string(points) + "-" + std::to_string(r));
            const double s = occ::bench::ProcessSeconds(
                {OCCNL_TOOL_PATH, "voxelize", seq_dir.string(), out.string(), "--preset", "mild",
                 "--frames", "0:" + std::to_string(last), "--threads", std::to_string(threads)});
            if (s < 0) {
                std::fprintf(stderr, "bench_voxelize_command: occnl voxelize failed on %s\n",
                             seq_dir.c_str());
                ++failed;
                break;
            }
            wall.push_back(s / frames);
            fs::remove_all(out);
        }
        if (wall.empty() || static_cast<int>(wall.size()) < runs) continue;
        std::sort(wall.begin(), wall.end());
        const occ::io::KittiSequence seq = occ::io::KittiSequence::Open(seq_dir);
        std::vector<int> picked;
        for (int f = 0; f <= 5 * (ref_frames - 1); f += 5) picked.push_back(f);
        // The reference alone varies by about 20 % from run to run here: its median of `runs`
        // (at most 3) runs.
        std::vector<double> refs;
        for (int r = 0; r < std::min(runs, 3); ++r) refs.push_back(Reference(seq, mild, picked));
        std::sort(refs.begin(), refs.end());
        const double ref = refs[refs.size() / 2];
        char name[64];
        std::snprintf(name, sizeof name, "%lld points/scan",
                      static_cast<long long>(sum.points / std::max(1, sum.scans)));
        std::printf("%-26s %10.3f (%6.3f-%6.3f)      %14.3f %7.1fx\n", name, wall[wall.size() / 2],
                    wall.front(), wall.back(), ref, ref / wall[wall.size() / 2]);
        std::fflush(stdout);
    }
    if (!keep) fs::remove_all(root);
    return failed == 0 ? 0 : 1;
}
