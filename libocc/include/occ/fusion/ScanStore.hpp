#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <future>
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
/// windows in flight, never the whole sequence. Thread-safe; each scan is read once: a thread that
/// asks for a scan another thread is loading waits for it instead of reading it again.
class ScanStore {
  public:
    ScanStore(const io::KittiSequence& sequence, const FusionConfig& config);

    /// The filtered scan t (loaded and validated on first use).
    std::shared_ptr<const FilteredScan> Get(int t);
    /// Forgets every scan with index < t.
    void DropBefore(int t);
    std::size_t Cached() const;
    /// Scans read from disk so far (a scan is read again only after it was dropped, or after its
    /// reading failed).
    std::int64_t Reads() const { return reads_.load(); }

  private:
    const io::KittiSequence& sequence_;
    FusionConfig config_;
    mutable std::mutex mutex_;
    struct Slot {
        std::shared_future<std::shared_ptr<const FilteredScan>> scan;
        std::uint64_t load = 0;  ///< which load made it (a failed load removes only its own)
    };
    std::map<int, Slot> scans_;
    std::uint64_t loads_ = 0;  ///< guarded by mutex_
    std::atomic<std::int64_t> reads_{0};
};

/// The frame loop of every command that fuses windows (voxelize, pack build): runs `work(i)` for
/// each i < frames.size() in parallel, in batches of two frames per thread (at least two), batch
/// after batch. After each batch the store forgets the scans no later frame's window needs (those
/// before the next batch's first frame minus `past`), so memory is bounded by the windows in
/// flight. `frames` is increasing; `threads` is the parallelism `work` runs under (it sizes the
/// batches only: no output depends on it).
void ForEachFrameInBatches(ScanStore& store, const std::vector<int>& frames, int past, int threads,
                           const std::function<void(std::size_t)>& work);

}  // namespace occ::fusion
