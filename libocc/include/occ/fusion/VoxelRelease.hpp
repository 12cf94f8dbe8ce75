#pragma once

// Which voxelizer wrote a voxels/ folder. Before 2020-08-24 the official voxelizer's writer moved
// its output index one voxel too far (jbehley/voxelizer #4, semantic-kitti-api #49): every file
// of a frame (.bin, .label, .invalid, .occluded) holds voxel n at index n + 1, so the scene sits
// one voxel higher (z is the fastest index; the top voxel of a column lands on the bottom of the
// next), index 0 holds 0 and the last voxel is lost. The SSC data downloaded before that date is
// such a release. A frame's .bin is its own scan voxelized alone, so comparing it with the scan
// voxelized here tells the releases apart.
#include <filesystem>
#include <string>
#include <vector>

#include "occ/core/GridSpec.hpp"
#include "occ/io/KittiSequence.hpp"

namespace occ::fusion {

/// The input occupancy of `frame` (0/1 per voxel of `grid`, file order): its scan alone, filtered
/// and voxelized as the official tool makes a .bin.
std::vector<std::uint8_t> ScanOccupancy(const io::KittiSequence& seq, int frame,
                                        const GridSpec& grid);

/// What the pre-2020-08 writer made of `voxels` (any per-voxel array in file order): element n
/// moved to n + 1, element 0 set to 0, the last dropped.
template <typename T>
std::vector<T> ShiftUpOneVoxel(const std::vector<T>& voxels) {
    std::vector<T> out(voxels.size(), T{0});
    for (std::size_t n = 0; n + 1 < voxels.size(); ++n) out[n + 1] = voxels[n];
    return out;
}

enum class VoxelRelease {
    kCurrent,    ///< the .bin files equal their scans voxelized
    kShifted,    ///< they equal their scans voxelized and shifted up one voxel, and not unshifted
    kMixed,      ///< some frames are one, some the other
    kUnmatched,  ///< neither (another tool, another calibration or grid, or scans of another drive)
    kUnchecked,  ///< no frame could be compared (no .bin, no scan, or empty scans)
};

/// One compared frame: mismatching voxels as the file is and with the scan shifted up one.
struct FrameRelease {
    int frame = 0;
    long long occupied = 0;  ///< voxels occupied by the scan voxelized here
    long long differ = 0;    ///< voxels where the .bin differs from it
    long long differ_shifted = 0;
    VoxelRelease release = VoxelRelease::kUnchecked;
};

struct ReleaseCheck {
    VoxelRelease release = VoxelRelease::kUnchecked;
    std::vector<FrameRelease> frames;
    /// One line: which release, on which frames, with the counts.
    std::string Describe(const std::filesystem::path& voxels) const;
};

/// Compares up to `max_frames` frames of `voxels` (the first, the last and ones between, among
/// those with a .bin and a scan) with their scans voxelized. A frame matches a side when at most
/// 0.1 % of its occupied voxels differ (the releases differ by 10-60 %: a shift changes both
/// ends of every vertical run).
ReleaseCheck CheckVoxelRelease(const io::KittiSequence& seq, const std::filesystem::path& voxels,
                               int max_frames = 3);

/// Throws occ::Error naming `voxels` when CheckVoxelRelease finds the shifted (or a mixed)
/// release, unless `allow` (the commands' --allow-shifted-voxels).
void RefuseShiftedVoxels(const io::KittiSequence& seq, const std::filesystem::path& voxels,
                         bool allow);

}  // namespace occ::fusion
