// bench_voxelize_command: `occnl voxelize --preset mild` on frames 0, 5, 10, 15 of a generated
// sequence, as a user runs it (one process per run: start-up, reading 86 scans, fusion, ray
// casting, writing), at several densities (points per scan), against the naive single-threaded
// path of the official voxelizer (std::map votes, ray casting with the official per-pass cache,
// reference:: in libocc/fusion) on the same frames in the same run. The reference is timed on
// fusion and ray casting only, not on reading the scans, so the ratio is a lower bound.
//   bench_voxelize_command [--points 60000,123000] [--frames 4] [--reference-frames 1]
//                          [--runs 3] [--threads 2] [--keep]
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

#include "occ/fusion/Voxelizer.hpp"
#include "occ/synth/Scenario.hpp"
#include "occ/synth/SequenceWriter.hpp"

extern char** environ;

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
}

// Wall seconds of one run of argv, output to /dev/null; negative if it failed.
double Run(std::vector<std::string> argv) {
    std::vector<char*> args;
    for (std::string& s : argv) args.push_back(s.data());
    args.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", 1 /* O_WRONLY */, 0);
    posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", 1, 0);
    const auto t0 = Clock::now();
    pid_t pid = 0;
    const int rc = posix_spawn(&pid, args[0], &actions, nullptr, args.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    if (rc != 0) return -1;
    int status = 0;
    waitpid(pid, &status, 0);
    const double s = Since(t0);
    return WIFEXITED(status) && WEXITSTATUS(status) == 0 ? s : -1;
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

std::string Cpu() {
    std::string model = "unknown";
    if (FILE* f = std::fopen("/proc/cpuinfo", "r")) {
        char line[512];
        while (std::fgets(line, sizeof line, f) != nullptr) {
            if (std::strncmp(line, "model name", 10) == 0) {
                const char* v = std::strchr(line, ':');
                if (v != nullptr) model = v + 2;
                model.erase(model.find_last_not_of("\n ") + 1);
                break;
            }
        }
        std::fclose(f);
    }
    return model;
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
        last, threads, frames, runs, Cpu().c_str());
    std::printf(
        "reference: the official algorithm's naive path, 1 thread, fusion + ray casting "
        "of %d frame(s), reading excluded\n\n",
        ref_frames);
    std::printf("%-26s %28s %14s %8s\n", "sequence", "command s/frame (med min-max)",
                "reference s/fr", "ratio");
    int failed = 0;
    for (const int points : densities) {
        const fs::path dataset = root / ("p" + std::to_string(points));
        occ::synth::SynthConfig config = occ::synth::LoadSynthPreset("standard");
        if (points > 0) config = occ::synth::WithPointsPerScan(config, 1, points);
        const occ::synth::Scenario sc(config, 1, scans);
        occ::synth::SynthWriteOptions w;
        const occ::synth::SynthSummary sum = occ::synth::WriteSyntheticSequence(dataset, sc, w);
        const fs::path seq_dir = dataset / "sequences/00";
        std::vector<double> wall;
        for (int r = 0; r < runs; ++r) {
            const fs::path out = root / ("vox-" + std::to_string(points) + "-" + std::to_string(r));
            const double s = Run({OCCNL_TOOL_PATH, "voxelize", seq_dir.string(), out.string(),
                                  "--preset", "mild", "--frames", "0:" + std::to_string(last),
                                  "--threads", std::to_string(threads)});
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
        const double ref = Reference(seq, mild, picked);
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
