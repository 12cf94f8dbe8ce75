#include "occ/fusion/ScanStore.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "occ/core/Error.hpp"

namespace occ::fusion {

FilteredScan FilterScan(const io::LabeledScan& scan, const FusionConfig& config) {
    FilteredScan out;
    out.index = scan.index;
    out.raw_points = scan.points.rows();
    const bool labelled = !scan.labels.empty();
    const auto raw = static_cast<std::size_t>(scan.points.rows());
    // Sized for every point, written by index and cut to the kept ones at the end (no reallocation,
    // no per-point capacity checks).
    out.xyz.resize(3 * raw);
    out.semantic.resize(raw);
    out.instance.resize(raw);
    float* xyz = out.xyz.data();
    std::uint16_t* semantic = out.semantic.data();
    std::uint16_t* instance = out.instance.data();
    const float* p = scan.points.data();  // row-major x, y, z, remission
    const std::uint32_t* labels = labelled ? scan.labels.data() : nullptr;
    std::size_t kept = 0;
    bool any_labelled = false;
    for (std::size_t n = 0; n < raw; ++n) {
        const std::uint32_t label = labelled ? labels[n] : 0u;
        any_labelled = any_labelled || SemanticOf(label) > 0;
        const float x = p[4 * n];
        const float y = p[4 * n + 1];
        const float z = p[4 * n + 2];
        // Official fillVoxelGrid: Eigen float norm, then the car box in the scan's own frame.
        const float range = Eigen::Vector3f(x, y, z).norm();
        if (range < config.min_range || range > config.max_range) continue;
        if (config.ego_filter && x < 3.0f && x > -2.0f && std::abs(y) < 2.0f) continue;
        xyz[3 * kept] = x;
        xyz[3 * kept + 1] = y;
        xyz[3 * kept + 2] = z;
        semantic[kept] = SemanticOf(label);
        instance[kept] = InstanceOf(label);
        ++kept;
    }
    out.any_labelled = any_labelled;
    out.xyz.resize(3 * kept);
    out.semantic.resize(kept);
    out.instance.resize(kept);
    return out;
}

ScanStore::ScanStore(const io::KittiSequence& sequence, const FusionConfig& config)
    : sequence_(sequence), config_(config) {}

std::shared_ptr<const FilteredScan> ScanStore::Get(int t) {
    std::promise<std::shared_ptr<const FilteredScan>> mine;
    std::shared_future<std::shared_ptr<const FilteredScan>> scan;
    bool load = false;
    std::uint64_t my_load = 0;
    {
        std::lock_guard<std::mutex> lock(mutex_);
        const auto it = scans_.find(t);
        if (it != scans_.end()) {
            scan = it->second.scan;
        } else {
            scan = mine.get_future().share();
            my_load = ++loads_;
            scans_.emplace(t, Slot{scan, my_load});
            load = true;
        }
    }
    if (load) {
        // Outside the lock, so that threads read different scans in parallel; a thread that
        // wants this one meanwhile waits on the future instead of reading it a second time.
        ++reads_;
        try {
            mine.set_value(
                std::make_shared<const FilteredScan>(FilterScan(sequence_.Load(t), config_)));
        } catch (...) {
            mine.set_exception(std::current_exception());  // every waiter gets the error
            // A later call reads the file again: the slot goes, unless it was dropped meanwhile
            // and another load has made its own.
            std::lock_guard<std::mutex> lock(mutex_);
            const auto it = scans_.find(t);
            if (it != scans_.end() && it->second.load == my_load) scans_.erase(it);
        }
    }
    return scan.get();
}

void ScanStore::DropBefore(int t) {
    std::lock_guard<std::mutex> lock(mutex_);
    scans_.erase(scans_.begin(), scans_.lower_bound(t));
}

std::size_t ScanStore::Cached() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return scans_.size();
}

void ForEachFrameInBatches(ScanStore& store, const std::vector<int>& frames, int past, int threads,
                           const std::function<void(std::size_t)>& work) {
    const std::size_t batch = static_cast<std::size_t>(std::max(2, 2 * threads));
    for (std::size_t b0 = 0; b0 < frames.size(); b0 += batch) {
        const std::size_t b1 = std::min(frames.size(), b0 + batch);
        tbb::parallel_for(b0, b1, [&](std::size_t i) { work(i); });
        if (b1 < frames.size()) store.DropBefore(frames[b1] - past);
    }
}

}  // namespace occ::fusion
