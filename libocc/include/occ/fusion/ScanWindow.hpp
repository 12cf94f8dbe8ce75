#pragma once

#include <vector>

namespace occ::fusion {

/// Which scans make the voxel frame anchored at scan `anchor`.
struct ScanWindow {
    int anchor = 0;
    /// The official voxelizer's "past" list, which is the FUTURE scans: anchor+1 .. anchor+future
    /// clipped at the last scan; the last scan of a sequence gets itself (so it is fused twice).
    std::vector<int> future;
    /// anchor-1 down to anchor-past, clipped at 0 (not fused by the official tool).
    std::vector<int> past;

    /// Every scan fused into the labels, with multiplicity: anchor, future..., past...
    std::vector<int> LabelScans() const;
    /// Scans whose sensor origins cast the invalid rays, in casting order: future (official order),
    /// then past from the nearest.
    std::vector<int> OriginScans() const;
};

/// The window of `anchor` in a sequence of `num_scans` scans.
ScanWindow MakeWindow(int anchor, int num_scans, int past, int future);

}  // namespace occ::fusion
