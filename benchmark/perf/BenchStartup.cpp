// bench_startup: how long the commands take as a user runs them, one process per call, start-up
// and loading included: `occnl --version`, `occnl eval` on one frame, `occnl-bench --version` and
// `occnl-train --version`. The reference in the same run is the same program with the viz plug-in
// (occnl-viz.so: PCL, VTK, OpenCV, GDAL, assimp) preloaded, which is what every call paid when the
// programs linked the viz libraries directly. Runs are interleaved (ours, reference) and the
// median, fastest and slowest of each are printed in milliseconds.
//   bench_startup [--runs 20] [--dir DIR] [--keep]
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "BenchTimer.hpp"

namespace fs = std::filesystem;

namespace {

// Runs argv with `preload` as LD_PRELOAD if not empty (and no LD_PRELOAD otherwise).
double RunOnce(const std::vector<std::string>& argv, const std::string& preload) {
    std::vector<std::string> env;
    for (char** e = environ; *e != nullptr; ++e) {
        if (std::strncmp(*e, "LD_PRELOAD=", 11) != 0) env.emplace_back(*e);
    }
    if (!preload.empty()) env.push_back("LD_PRELOAD=" + preload);
    return occ::bench::ProcessSeconds(argv, env);
}

struct Spread {
    double median = 0, fastest = 0, slowest = 0;
};

Spread Of(std::vector<double> t) {
    std::sort(t.begin(), t.end());
    return {t[t.size() / 2], t.front(), t.back()};
}

bool Check(const std::vector<std::string>& argv) {
    if (RunOnce(argv, "") >= 0) return true;
    std::string line;
    for (const std::string& a : argv) line += " " + a;
    std::fprintf(stderr, "bench_startup: failed:%s\n", line.c_str());
    return false;
}

}  // namespace

int main(int argc, char** argv) {
    int runs = 20;
    fs::path dir =
        fs::temp_directory_path() / ("occnl-bench-startup-" + std::to_string(::getpid()));
    bool keep = false;
    for (int i = 1; i < argc; ++i) {
        if (std::strcmp(argv[i], "--runs") == 0 && i + 1 < argc) {
            runs = std::max(3, std::stoi(argv[++i]));
        } else if (std::strcmp(argv[i], "--dir") == 0 && i + 1 < argc) {
            dir = argv[++i];
        } else if (std::strcmp(argv[i], "--keep") == 0) {
            keep = true;
        } else {
            std::fprintf(stderr, "usage: bench_startup [--runs 20] [--dir DIR] [--keep]\n");
            return 2;
        }
    }
    {
        // Its own directory only: it is removed at the end (unless --keep).
        std::error_code ec;
        if (fs::exists(dir, ec)) {
            std::fprintf(stderr, "bench_startup: %s exists; give a directory that does not\n",
                         dir.c_str());
            return 2;
        }
    }
    const std::string occnl = OCCNL_TOOL_PATH;
    const std::string plugin = OCCNL_VIZ_PLUGIN_PATH;
    // One frame to score: a tiny synthetic sequence 08, voxelized at frame 0, its own labels as
    // the prediction.
    const fs::path kitti = dir / "kitti";
    if (!Check({occnl, "synth", kitti.string(), "--sequence", "08", "--preset", "tiny", "--scans",
                "3"}) ||
        !Check({occnl, "voxelize", (kitti / "sequences/08").string(), (dir / "gt/08").string(),
                "--frames", "0:0"})) {
        return 1;
    }
    const fs::path pred = dir / "pred/sequences/08/predictions";
    fs::create_directories(pred);
    fs::copy_file(dir / "gt/08/000000.label", pred / "000000.label");

    struct Command {
        std::string name;
        std::vector<std::string> argv;
    };
    std::vector<Command> commands = {
        {"occnl --version", {occnl, "--version"}},
        {"occnl eval (1 frame)",
         {occnl, "eval", "--dataset", kitti.string(), "--predictions", (dir / "pred").string(),
          "--labels", (dir / "gt").string(), "--output", (dir / "scores.json").string(),
          "--force"}},
    };
#ifdef OCCNL_BENCH_PATH
    commands.push_back({"occnl-bench --version", {OCCNL_BENCH_PATH, "--version"}});
#endif
#ifdef OCCNL_TRAIN_PATH
    commands.push_back({"occnl-train --version", {OCCNL_TRAIN_PATH, "--version"}});
#endif
    std::printf("start-up as a user runs it: %d runs each, interleaved; CPU %s\n", runs,
                occ::bench::CpuModel().c_str());
    std::printf("reference: the same program with %s preloaded (the viz libraries linked in)\n\n",
                plugin.c_str());
    std::printf("%-24s %26s %26s %8s\n", "command", "ours ms (median min-max)",
                "reference ms (med min-max)", "ratio");
    int failed = 0;
    for (const Command& c : commands) {
        if (!Check(c.argv)) {
            ++failed;
            continue;
        }
        std::vector<double> ours, ref;
        for (int r = 0; r < runs; ++r) {
            ours.push_back(RunOnce(c.argv, ""));
            ref.push_back(RunOnce(c.argv, plugin));
        }
        if (*std::min_element(ours.begin(), ours.end()) < 0 ||
            *std::min_element(ref.begin(), ref.end()) < 0) {
            std::fprintf(stderr, "bench_startup: %s failed during the runs\n", c.name.c_str());
            ++failed;
            continue;
        }
        const Spread a = Of(ours);
        const Spread b = Of(ref);
        std::printf("%-24s %8.1f (%6.1f-%7.1f) %8.1f (%6.1f-%7.1f) %7.1fx\n", c.name.c_str(),
                    1e3 * a.median, 1e3 * a.fastest, 1e3 * a.slowest, 1e3 * b.median,
                    1e3 * b.fastest, 1e3 * b.slowest, b.median / a.median);
    }
    if (!keep) {
        std::error_code ec;
        fs::remove_all(dir, ec);
    }
    return failed == 0 ? 0 : 1;
}
