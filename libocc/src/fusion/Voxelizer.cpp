#include "occ/fusion/Voxelizer.hpp"

#include <tbb/global_control.h>

#include <mutex>
#include <nlohmann/json.hpp>

#include "common/GridJson.hpp"
#include "occ/core/Error.hpp"
#include "occ/core/Stopwatch.hpp"
#include "occ/core/Version.hpp"
#include "occ/io/Files.hpp"

namespace occ::fusion {

namespace fs = std::filesystem;

std::int64_t DilateFrame(VoxelFrame& voxels, const GridSpec& grid, const ClassTable& classes,
                         int steps) {
    if (steps <= 0) return 0;
    std::vector<std::uint8_t> dynamic(65536, 0);
    for (const RawClass& c : classes.RawClasses()) dynamic[c.raw] = c.moving ? 1 : 0;
    std::int64_t dilated = 0;
    for (int d = 0; d < steps; ++d) {
        // A dilated voxel now holds a (dynamic) label: it counts as occupied, so it is occluded
        // and never invalid, like every occupied voxel of the official masks.
        for (const std::int64_t n : DilateDynamic(voxels.labels, grid, dynamic)) {
            voxels.occluded[static_cast<std::size_t>(n)] = 1;
            voxels.invalid[static_cast<std::size_t>(n)] = 0;
            ++dilated;
        }
    }
    return dilated;
}

std::optional<FrameResult> VoxelizeFrame(const io::KittiSequence& seq, ScanStore& store, int frame,
                                         const FusionConfig& config, const ClassTable& classes,
                                         bool want_cloud) {
    Stopwatch clock;
    const ScanWindow window = MakeWindow(frame, seq.NumScans(), config.past, config.future);
    // Official gen_data: a frame is stored only if some point of its future scans is labelled.
    bool labelled = false;
    for (const int t : window.future) labelled = labelled || store.Get(t)->any_labelled;
    if (!labelled) return std::nullopt;

    const Eigen::Matrix4f& anchor_pose = seq.Pose(frame);
    std::vector<std::shared_ptr<const FilteredScan>> held;
    std::vector<const FilteredScan*> scans;
    std::vector<Eigen::Matrix4f> transforms;
    for (const int t : window.LabelScans()) {
        held.push_back(store.Get(t));
        scans.push_back(held.back().get());
        transforms.push_back(AnchorTransform(anchor_pose, seq.Pose(t)));
    }
    FrameResult r;
    r.frame = frame;
    FusedGrid target = Fuse(scans, transforms, config.grid, want_cloud ? &r.cloud : nullptr);
    // The input is the anchor scan alone, whatever the label window (protocol page).
    const FusedGrid input = Fuse({scans.front()}, {transforms.front()}, config.grid);
    r.fused_points = target.points;
    r.input_points = input.points;
    r.voxels.input.resize(input.labels.size());
    for (std::size_t v = 0; v < input.labels.size(); ++v)
        r.voxels.input[v] = input.labels[v] > 0 ? 1 : 0;
    r.fuse_seconds = clock.Seconds();

    clock.Restart();
    std::vector<Eigen::Vector3f> origins;
    for (const int t : window.OriginScans()) {
        origins.push_back(AnchorTransform(anchor_pose, seq.Pose(t)).col(3).head<3>());
    }
    Masks masks = ComputeMasks(target.occupied, config.grid, origins, config.masks);
    r.origins = static_cast<int>(origins.size()) + 1;
    r.casts = masks.casts;
    r.steps = masks.steps;
    r.voxels.labels = std::move(target.labels);
    r.voxels.occluded = std::move(masks.occluded);
    r.voxels.invalid = std::move(masks.invalid);
    r.dilated = DilateFrame(r.voxels, config.grid, classes, config.dilate);
    r.cast_seconds = clock.Seconds();
    return r;
}

VoxelizeSummary VoxelizeSequence(const io::KittiSequence& seq, const fs::path& out_dir,
                                 const FusionConfig& config, const ClassTable& classes,
                                 const VoxelizeOptions& opt) {
    config.Validate();
    if (!seq.HasLabels()) {
        Fail(io::ShortPath(seq.Dir() / "labels", 2), ": missing; voxelization fuses point labels");
    }
    const Stopwatch clock;
    const int last =
        opt.last_frame < 0 ? seq.NumScans() - 1 : std::min(opt.last_frame, seq.NumScans() - 1);
    std::vector<int> frames;
    for (const int f : seq.VoxelFrames(config.stride)) {
        if (f >= opt.first_frame && f <= last) frames.push_back(f);
    }
    io::MakeDirectories(out_dir);

    std::unique_ptr<tbb::global_control> limit;
    if (opt.threads > 0) {
        limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                      static_cast<std::size_t>(opt.threads));
    }
    const int threads = static_cast<int>(
        tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism));
    ScanStore store(seq, config);
    VoxelizeSummary sum;
    std::mutex mutex;
    int done = 0;
    std::vector<std::optional<FrameResult>> results(frames.size());
    ForEachFrameInBatches(store, frames, config.past, threads, [&](std::size_t f) {
        std::optional<FrameResult> r =
            VoxelizeFrame(seq, store, frames[f], config, classes, static_cast<bool>(opt.on_cloud));
        if (r) {
            io::WriteVoxelFrame(out_dir, io::FrameName(r->frame), r->voxels, config.grid);
            r->voxels = {};
        }
        std::lock_guard<std::mutex> lock(mutex);
        if (r && opt.on_cloud) opt.on_cloud(r->frame, r->cloud);
        if (r) r->cloud = {};
        results[f] = std::move(r);
        sum.peak_cached_scans = std::max(sum.peak_cached_scans, store.Cached());
        if (opt.on_progress) opt.on_progress(++done, static_cast<int>(frames.size()));
    });
    for (std::size_t f = 0; f < frames.size(); ++f) {
        const std::optional<FrameResult>& r = results[f];
        if (!r) {
            sum.skipped.push_back(frames[f]);
            continue;
        }
        sum.written.push_back(r->frame);
        sum.fuse_seconds += r->fuse_seconds;
        sum.cast_seconds += r->cast_seconds;
        sum.fused_points += r->fused_points;
    }
    sum.seconds = clock.Seconds();

    nlohmann::json manifest;
    manifest["tool"] = ToolString("occnl");
    manifest["sequence"] = seq.Dir().string();
    manifest["scans"] = seq.NumScans();
    manifest["sequence_id"] = seq.Identity();
    manifest["config"] = {{"past", config.past},
                          {"future", config.future},
                          {"dilate", config.dilate},
                          {"masks", ToString(config.masks)},
                          {"min_range", config.min_range},
                          {"max_range", config.max_range},
                          {"ego_filter", config.ego_filter},
                          {"stride", config.stride}};
    manifest["grid"] = detail::GridToJson(config.grid);
    manifest["frames_written"] = sum.written;
    manifest["frames_skipped"] = sum.skipped;
    manifest["class_table"] = classes.Source();
    io::WriteAtomic(out_dir / "voxelize.json", manifest.dump(2) + "\n");
    return sum;
}

}  // namespace occ::fusion
