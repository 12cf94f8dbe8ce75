// bench_voxelize: frames per second of the voxelizer on the `dense-traffic` synthetic preset (64
// beams, ~116k points per scan, 256 x 256 x 32 grid), mild and moderate windows, with the split
// between fusion and ray casting, against the naive single-threaded reference of the official
// algorithm (std::map votes, uncached-structure ray casting) measured in the same run. Each
// measurement is repeated (--repeat, interleaved: fast 1 thread, fast N threads, reference) and the
// fastest repetition of each is reported, which keeps a noisy shared host's stalls out of the
// ratios. With --points-per-scan N the sensor is scaled to about N points per scan (occnl synth's
// option).
//   bench_voxelize [--scans 120] [--frames 4] [--reference-frames 1] [--threads 2] [--repeat 3]
//                  [--points-per-scan N]
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <string>

#include "occ/fusion/Voxelizer.hpp"
#include "occ/io/ClassTableIo.hpp"
#include "occ/io/Files.hpp"
#include "occ/synth/Scenario.hpp"
#include "occ/synth/SequenceWriter.hpp"

namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
}

struct Run {
    double seconds = 0, fuse = 0, cast = 0;
    long long fused_points = 0, casts = 0, steps = 0;
    int frames = 0, origins = 0;
};

Run Fast(const occ::io::KittiSequence& seq, const occ::fusion::FusionConfig& c,
         const std::vector<int>& frames, int threads) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                              static_cast<std::size_t>(threads));
    occ::fusion::ScanStore store(seq, c);
    for (int f : frames) {  // warm the scan cache: loading is I/O, timed separately
        for (int t : occ::fusion::MakeWindow(f, seq.NumScans(), c.past, c.future).LabelScans())
            store.Get(t);
    }
    Run r;
    std::mutex m;
    const auto t0 = Clock::now();
    tbb::parallel_for(std::size_t{0}, frames.size(), [&](std::size_t n) {
        const auto fr =
            occ::fusion::VoxelizeFrame(seq, store, frames[n], c, occ::io::DefaultClassTable());
        std::lock_guard<std::mutex> lock(m);
        r.fuse += fr->fuse_seconds;
        r.cast += fr->cast_seconds;
        r.fused_points += fr->fused_points;
        r.casts += fr->casts;
        r.steps += fr->steps;
        r.origins = fr->origins;
        ++r.frames;
    });
    r.seconds = Since(t0);
    return r;
}

Run Reference(const occ::io::KittiSequence& seq, const occ::fusion::FusionConfig& c,
              const std::vector<int>& frames) {
    occ::fusion::ScanStore store(seq, c);
    Run r;
    for (int f : frames) {
        const occ::fusion::ScanWindow w =
            occ::fusion::MakeWindow(f, seq.NumScans(), c.past, c.future);
        std::vector<std::shared_ptr<const occ::fusion::FilteredScan>> held;
        std::vector<const occ::fusion::FilteredScan*> scans;
        std::vector<Eigen::Matrix4f> transforms;
        for (int t : w.LabelScans()) {
            held.push_back(store.Get(t));
            scans.push_back(held.back().get());
            transforms.push_back(occ::fusion::AnchorTransform(seq.Pose(f), seq.Pose(t)));
        }
        const auto t0 = Clock::now();
        const occ::fusion::FusedGrid fused =
            occ::fusion::reference::FuseOfficial(scans, transforms, c.grid);
        occ::fusion::reference::FuseOfficial({scans.front()}, {transforms.front()},
                                             c.grid);  // the input grid
        r.fuse += Since(t0);
        std::vector<Eigen::Vector3f> origins;
        for (int t : w.OriginScans())
            origins.push_back(
                occ::fusion::AnchorTransform(seq.Pose(f), seq.Pose(t)).col(3).head<3>());
        const auto t1 = Clock::now();
        occ::fusion::reference::ComputeMasksOfficial(fused.occupied, c.grid, origins);
        r.cast += Since(t1);
        r.fused_points += fused.points;
        ++r.frames;
    }
    r.seconds = r.fuse + r.cast;
    return r;
}

void Print(const char* name, const Run& r) {
    std::printf(
        "  %-34s %6.2f frames/s  %7.3f s/frame (fuse %.3f + cast %.3f per frame, summed over "
        "threads)  "
        "%.1f Mpoints/s\n",
        name, r.frames / r.seconds, r.seconds / r.frames, r.fuse / r.frames, r.cast / r.frames,
        static_cast<double>(r.fused_points) / r.seconds * 1e-6);
}

}  // namespace

int main(int argc, char** argv) {
    int scans = 120, frames = 4, ref_frames = 1, threads = 2, repeat = 3, points = 0;
    for (int i = 1; i + 1 < argc; i += 2) {
        if (std::strcmp(argv[i], "--scans") == 0) scans = std::stoi(argv[i + 1]);
        if (std::strcmp(argv[i], "--frames") == 0) frames = std::stoi(argv[i + 1]);
        if (std::strcmp(argv[i], "--reference-frames") == 0) ref_frames = std::stoi(argv[i + 1]);
        if (std::strcmp(argv[i], "--threads") == 0) threads = std::stoi(argv[i + 1]);
        if (std::strcmp(argv[i], "--repeat") == 0) repeat = std::max(1, std::stoi(argv[i + 1]));
        if (std::strcmp(argv[i], "--points-per-scan") == 0) points = std::stoi(argv[i + 1]);
    }
    const std::filesystem::path root =
        std::filesystem::temp_directory_path() / "occnl-bench-voxelize";
    occ::synth::SynthWriteOptions w;
    w.force = true;
    occ::synth::SynthConfig sensor = occ::synth::LoadSynthPreset("dense-traffic");
    if (points > 0) sensor = occ::synth::WithPointsPerScan(sensor, 1, points);
    sensor.camera.enabled = false;  // the voxelizer reads no images
    const occ::synth::Scenario sc(sensor, 1, scans);
    std::printf("dense-traffic preset, %d firings per revolution%s\n", sensor.lidar.azimuth_steps,
                points > 0
                    ? (" (scaled to about " + std::to_string(points) + " points per scan)").c_str()
                    : "");
    occ::synth::WriteSyntheticSequence(root, sc, w);
    const occ::io::KittiSequence seq = occ::io::KittiSequence::Open(root / "sequences/00");
    // Frames from the middle, so that moderate has its full 70 past scans.
    std::vector<int> picked;
    for (int f = 75; static_cast<int>(picked.size()) < frames && f < scans; f += 5)
        picked.push_back(f);
    std::vector<int> ref_picked = picked;
    ref_picked.resize(std::min(picked.size(), static_cast<std::size_t>(std::max(0, ref_frames))));
    for (const char* preset : {"mild", "moderate"}) {
        const occ::fusion::FusionConfig c = occ::fusion::TrailingPreset(preset);
        Run fast1, fastn, ref;
        for (int r = 0; r < repeat; ++r) {
            const auto keep_faster = [](Run& best, const Run& now) {
                if (best.frames == 0 || now.seconds < best.seconds) best = now;
            };
            keep_faster(fast1, Fast(seq, c, picked, 1));
            keep_faster(fastn, Fast(seq, c, picked, threads));
            keep_faster(ref, Reference(seq, c, ref_picked));
        }
        std::printf(
            "%s (%d label scans, %d sensor origins, %.2f M points fused per frame, %lld casts and "
            "%.1f M "
            "steps per frame; fastest of %d runs each)\n",
            preset, 1 + c.past + c.future, fast1.origins,
            static_cast<double>(fast1.fused_points) / fast1.frames * 1e-6,
            fast1.casts / fast1.frames, static_cast<double>(fast1.steps) / fast1.frames * 1e-6,
            repeat);
        Print("naive reference, 1 thread", ref);
        Print("fast path, 1 thread", fast1);
        Print(("fast path, " + std::to_string(threads) + " threads").c_str(), fastn);
        std::printf(
            "  speed-up over the reference: %.1fx (1 thread), %.1fx (%d threads); fusion %.1fx, "
            "casting %.1fx\n",
            (ref.seconds / ref.frames) / (fast1.seconds / fast1.frames),
            (ref.seconds / ref.frames) / (fastn.seconds / fastn.frames), threads,
            (ref.fuse / ref.frames) / (fast1.fuse / fast1.frames),
            (ref.cast / ref.frames) / (fast1.cast / fast1.frames));
    }
    // The official masks against the geometric mode on one mild frame.
    {
        occ::fusion::FusionConfig c = occ::fusion::TrailingPreset("mild");
        occ::fusion::ScanStore store(seq, c);
        const auto official =
            occ::fusion::VoxelizeFrame(seq, store, picked.front(), c, occ::io::DefaultClassTable());
        c.masks = occ::fusion::MaskMode::kGeometric;
        const auto t0 = Clock::now();
        const auto geometric =
            occ::fusion::VoxelizeFrame(seq, store, picked.front(), c, occ::io::DefaultClassTable());
        const double geo_s = Since(t0);
        double occ_diff = 0, inv_diff = 0, occ_ones = 0, inv_ones = 0;
        for (std::size_t v = 0; v < official->voxels.occluded.size(); ++v) {
            occ_diff += official->voxels.occluded[v] != geometric->voxels.occluded[v];
            inv_diff += official->voxels.invalid[v] != geometric->voxels.invalid[v];
            occ_ones += official->voxels.occluded[v];
            inv_ones += official->voxels.invalid[v];
        }
        const double n = static_cast<double>(official->voxels.occluded.size());
        std::printf(
            "official vs geometric masks (frame %d, mild): occluded differs on %.0f voxels (%.2f "
            "%% of the grid, "
            "%.2f %% of the occluded), invalid on %.0f (%.2f %% of the grid, %.2f %% of the "
            "invalid); "
            "geometric frame %.2f s with %d threads\n",
            picked.front(), occ_diff, 100.0 * occ_diff / n, 100.0 * occ_diff / occ_ones, inv_diff,
            100.0 * inv_diff / n, 100.0 * inv_diff / inv_ones, geo_s, threads);
    }
    std::filesystem::remove_all(root);
    return 0;
}
