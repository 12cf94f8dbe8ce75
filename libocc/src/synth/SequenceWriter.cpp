#include "occ/synth/SequenceWriter.hpp"

#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <mutex>
#include <set>

#include "occ/core/Error.hpp"
#include "occ/core/Stopwatch.hpp"
#include "occ/core/Version.hpp"
#include "occ/io/ClassTableIo.hpp"
#include "occ/io/Files.hpp"
#include "occ/io/OutputDir.hpp"
#include "occ/io/Png.hpp"

namespace occ::synth {

namespace fs = std::filesystem;

namespace {

// The realised class shares: points per raw id over all scans (names from the shipped table).
std::string ClassSharesYaml(const std::map<std::uint16_t, std::int64_t>& per_class) {
    std::int64_t total = 0;
    std::int64_t moving = 0;
    const ClassTable& table = io::DefaultClassTable();
    for (const auto& [raw, n] : per_class) {
        total += n;
        if (table.Raw(raw).moving) moving += n;
    }
    const auto share = [&](std::int64_t n) {
        char buf[32];
        std::snprintf(buf, sizeof buf, "%.6f", total > 0 ? double(n) / double(total) : 0.0);
        return std::string(buf);
    };
    std::string y =
        "class_shares:   # realised: each raw id's points over all scans, and their share\n";
    y += "  points: " + std::to_string(total) + "\n";
    y += "  moving: " + share(moving) + "   # raw 252-259 together\n";
    y += "  classes:\n";
    for (const auto& [raw, n] : per_class) {
        y += "    - {raw: " + std::to_string(raw) + ", name: " + table.Raw(raw).name +
             ", points: " + std::to_string(n) + ", share: " + share(n) + "}\n";
    }
    return y;
}

std::string ScenarioYaml(const Scenario& sc, const SynthWriteOptions& opt,
                         const std::map<std::uint16_t, std::int64_t>& per_class) {
    std::string y;
    y += "# OccNL synthetic sequence: what made it (occnl synth). Regenerate with the same "
         "values.\n";
    y += "generator: " + ToolString("occnl synth") + "\n";
    y += "preset: " + sc.Config().name + "\n";
    y += "seed: " + std::to_string(sc.Seed()) + "\n";
    y += "sequence: \"" + opt.sequence + "\"\n";
    y += "scans: " + std::to_string(sc.NumScans()) + "\n";
    y += "rate_hz: " + std::to_string(sc.Config().lidar.rate_hz) + "\n";
    y += "azimuth_steps: " + std::to_string(sc.Config().lidar.azimuth_steps) + "\n";
    const CameraConfig& c = sc.Config().camera;
    y += "camera: {enabled: " + std::string(c.enabled ? "true" : "false") +
         ", width: " + std::to_string(c.width) + ", height: " + std::to_string(c.height) +
         ", focal: " + std::to_string(c.focal) + ", cx: " + std::to_string(c.cx) +
         ", cy: " + std::to_string(c.cy) +
         ", sun_azimuth_deg: " + std::to_string(c.sun_azimuth_deg) +
         ", sun_elevation_deg: " + std::to_string(c.sun_elevation_deg) +
         ", ambient: " + std::to_string(c.ambient) + ", texture: " + std::to_string(c.texture) +
         ", max_range: " + std::to_string(c.max_range) +
         ", truth: " + std::string(opt.save_camera_truth && c.enabled ? "truth/camera" : "none") +
         "}\n";
    y += "objects:\n";
    for (const Object& o : sc.GetWorld().Objects()) {
        const char* motion = o.motion == Motion::kStatic      ? "static"
                             : o.motion == Motion::kFollowEgo ? "follow-ego"
                                                              : "constant";
        y += "  - {instance: " + std::to_string(o.instance) + ", kind: " + o.kind +
             ", static_semantic: " + std::to_string(o.static_semantic) +
             ", moving_semantic: " + std::to_string(o.moving_semantic) + ", motion: " + motion +
             ", speed: " + std::to_string(o.speed) +
             ", start_time: " + std::to_string(o.start_time) + "}\n";
    }
    return y + ClassSharesYaml(per_class);
}

void WritePhotograph(const fs::path& dir, const std::string& name, const CameraFrame& frame,
                     bool with_truth) {
    io::WriteRgbPng(dir / "image_2" / (name + ".png"), frame.image);
    if (!with_truth) return;
    io::WriteAtomic(dir / "truth" / "camera" / (name + ".label"), frame.labels.data(),
                    frame.labels.size() * sizeof(std::uint32_t));
    io::WriteAtomic(dir / "truth" / "camera" / (name + ".depth"), frame.depth.data(),
                    frame.depth.size() * sizeof(float));
}

bool EverMoves(const Object& o) {
    return o.motion == Motion::kFollowEgo || (o.motion == Motion::kConstant && o.speed != 0.0);
}

}  // namespace

SynthSummary WriteSyntheticSequence(const fs::path& root, const Scenario& sc,
                                    const SynthWriteOptions& opt,
                                    const std::function<void(int)>& progress) {
    const Stopwatch clock;
    if (opt.sequence.empty() || opt.sequence.find('/') != std::string::npos) {
        Fail("synth: invalid sequence name '", opt.sequence, "'");
    }
    const fs::path sequences = root / "sequences";
    const fs::path final_dir = sequences / opt.sequence;
    std::error_code ec;
    // Staged beside the final directory and renamed into place: all or nothing (io/OutputDir).
    io::StagedOutput staged(final_dir, io::SynthOutput(), {}, opt.force);
    const fs::path tmp = staged.Dir();
    fs::create_directories(tmp / "velodyne");
    fs::create_directories(tmp / "labels");
    fs::create_directories(tmp / "truth");
    const bool photograph = sc.Config().camera.enabled;
    const bool camera_truth = photograph && opt.save_camera_truth;
    if (photograph) fs::create_directories(tmp / "image_2");
    if (camera_truth) fs::create_directories(tmp / "truth" / "camera");

    SynthSummary sum;
    std::vector<std::int64_t> counts(static_cast<std::size_t>(sc.NumScans()), 0);
    std::vector<std::vector<TruthBox>> truth(static_cast<std::size_t>(sc.NumScans()));
    std::vector<std::map<std::uint16_t, std::int64_t>> classes(
        static_cast<std::size_t>(sc.NumScans()));
    std::mutex progress_mutex;
    std::atomic<int> done{0};
    try {
        std::unique_ptr<tbb::global_control> limit;
        if (opt.threads > 0) {
            limit =
                std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                      static_cast<std::size_t>(opt.threads));
        }
        tbb::parallel_for(0, sc.NumScans(), [&](int i) {
            const SimulatedScan scan = sc.Scan(i);
            const std::string name = io::FrameName(i);
            io::WriteVelodyne(tmp / "velodyne" / (name + ".bin"), scan.points);
            io::WritePointLabels(tmp / "labels" / (name + ".label"), scan.labels);
            const auto u = static_cast<std::size_t>(i);
            counts[u] = scan.points.rows();
            for (std::uint32_t l : scan.labels) ++classes[u][SemanticOf(l)];
            truth[u] = sc.Truth(i);
            if (photograph) WritePhotograph(tmp, name, sc.Photograph(i), camera_truth);
            const int n = ++done;
            if (progress) {
                std::lock_guard<std::mutex> lock(progress_mutex);
                progress(n);
            }
        });
        std::vector<Eigen::Matrix4d> poses;
        for (int i = 0; i < sc.NumScans(); ++i) poses.push_back(sc.CameraPose(i));
        io::WritePoses(tmp / "poses.txt", poses);
        io::WriteCalib(tmp / "calib.txt", sc.GetCalib());
        io::WriteTimes(tmp / "times.txt", sc.Times());
        std::vector<TruthBox> all;
        for (const auto& t : truth) all.insert(all.end(), t.begin(), t.end());
        WriteTruthBoxes(tmp / "truth" / "boxes.txt", all);
        for (const auto& scan_classes : classes)
            for (const auto& [raw, n] : scan_classes) sum.points_per_class[raw] += n;
        io::WriteAtomic(tmp / "truth" / "scenario.yaml",
                        ScenarioYaml(sc, opt, sum.points_per_class));
        staged.Commit();
    } catch (const Error& e) {
        throw Error(staged.Public(e.what()));
    }
    sum.sequence_dir = final_dir;
    sum.scans = sc.NumScans();
    sum.images = photograph ? sc.NumScans() : 0;
    sum.min_points = counts.empty() ? 0 : *std::min_element(counts.begin(), counts.end());
    sum.max_points = counts.empty() ? 0 : *std::max_element(counts.begin(), counts.end());
    for (const std::int64_t n : counts) sum.points += n;
    sum.objects = static_cast<int>(sc.GetWorld().Objects().size());
    for (const Object& o : sc.GetWorld().Objects()) sum.moving_objects += EverMoves(o) ? 1 : 0;
    sum.seconds = clock.Seconds();
    return sum;
}

}  // namespace occ::synth
