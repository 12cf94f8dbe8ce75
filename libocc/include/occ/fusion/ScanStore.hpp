#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <vector>

#include "occ/fusion/FusionConfig.hpp"
#include "occ/io/KittiSequence.hpp"

namespace occ::fusion {

/// A scan after the per-point filters that do not depend on the anchor (range, ego box), in its
/// own velodyne frame, with its raw semantic ids and instance ids.
struct FilteredScan {
    int index = 0;
    std::vector<float> xyz;               ///< 3 floats per kept point
    std::vector<std::uint16_t> semantic;  ///< raw semantic id per kept point
    std::vector<std::uint16_t> instance;  ///< instance id per kept point
    bool any_labelled = false;            ///< some point (kept or not) has a semantic id > 0
    std::int64_t raw_points = 0;          ///< points in the file

    std::size_t Size() const { return semantic.size(); }
};

/// Applies the official per-point filters: range (Euclidean norm in float32) within
/// [min_range, max_range], and outside the ego box when enabled.
FilteredScan FilterScan(const io::LabeledScan& scan, const FusionConfig& config);

/// Loads scans on demand and keeps those still needed: memory is bounded by the scans of the
/// windows in flight, never the whole sequence. Thread-safe.
class ScanStore {
  public:
    ScanStore(const io::KittiSequence& sequence, const FusionConfig& config);

    /// The filtered scan t (loaded and validated on first use).
    std::shared_ptr<const FilteredScan> Get(int t);
    /// Forgets every scan with index < t.
    void DropBefore(int t);
    std::size_t Cached() const;

  private:
    const io::KittiSequence& sequence_;
    FusionConfig config_;
    mutable std::mutex mutex_;
    std::map<int, std::shared_ptr<const FilteredScan>> scans_;
};

}  // namespace occ::fusion
