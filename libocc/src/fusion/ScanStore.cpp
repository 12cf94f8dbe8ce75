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
    out.xyz.reserve(static_cast<std::size_t>(scan.points.rows()) * 3);
    out.semantic.reserve(static_cast<std::size_t>(scan.points.rows()));
    out.instance.reserve(static_cast<std::size_t>(scan.points.rows()));
    for (Eigen::Index n = 0; n < scan.points.rows(); ++n) {
        const std::uint32_t label = labelled ? scan.labels[static_cast<std::size_t>(n)] : 0u;
        if (SemanticOf(label) > 0) out.any_labelled = true;
        const float x = scan.points(n, 0);
        const float y = scan.points(n, 1);
        const float z = scan.points(n, 2);
        // Official fillVoxelGrid: Eigen float norm, then the car box in the scan's own frame.
        const float range = Eigen::Vector3f(x, y, z).norm();
        if (range < config.min_range || range > config.max_range) continue;
        if (config.ego_filter && x < 3.0f && x > -2.0f && std::abs(y) < 2.0f) continue;
        out.xyz.insert(out.xyz.end(), {x, y, z});
        out.semantic.push_back(SemanticOf(label));
        out.instance.push_back(InstanceOf(label));
    }
    return out;
}

ScanStore::ScanStore(const io::KittiSequence& sequence, const FusionConfig& config)
    : sequence_(sequence), config_(config) {}

std::shared_ptr<const FilteredScan> ScanStore::Get(int t) {
    {
        std::lock_guard<std::mutex> lock(mutex_);
        const auto it = scans_.find(t);
        if (it != scans_.end()) return it->second;
    }
    // Load outside the lock so that threads read different scans in parallel; a scan loaded twice
    // by two threads at once is harmless (identical content).
    auto scan = std::make_shared<const FilteredScan>(FilterScan(sequence_.Load(t), config_));
    std::lock_guard<std::mutex> lock(mutex_);
    return scans_.emplace(t, std::move(scan)).first->second;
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
