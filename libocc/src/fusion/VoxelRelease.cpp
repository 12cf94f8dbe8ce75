#include "occ/fusion/VoxelRelease.hpp"

#include <algorithm>

#include "occ/core/Error.hpp"
#include "occ/fusion/Fuser.hpp"
#include "occ/fusion/ScanStore.hpp"
#include "occ/io/Files.hpp"
#include "occ/io/VoxelIo.hpp"

namespace occ::fusion {

namespace fs = std::filesystem;

std::vector<std::uint8_t> ScanOccupancy(const io::KittiSequence& seq, int frame,
                                        const GridSpec& grid) {
    FusionConfig c;
    c.grid = grid;
    const FilteredScan scan = FilterScan(seq.Load(frame), c);
    // The official tool moves even the anchor scan by inv(T_a) * T_a, which is not exactly the
    // identity in float32: the same product keeps the bits of voxels/*.bin.
    const Eigen::Matrix4f self = AnchorTransform(seq.Pose(frame), seq.Pose(frame));
    const FusedGrid g = Fuse({&scan}, {self}, grid);
    std::vector<std::uint8_t> occ(g.labels.size());
    for (std::size_t i = 0; i < occ.size(); ++i) occ[i] = g.labels[i] > 0 ? 1 : 0;
    return occ;
}

namespace {

long long Differ(const std::vector<std::uint8_t>& a, const std::vector<std::uint8_t>& b) {
    long long n = 0;
    for (std::size_t i = 0; i < a.size(); ++i) n += (a[i] != 0) != (b[i] != 0) ? 1 : 0;
    return n;
}

FrameRelease CompareFrame(const io::KittiSequence& seq, const fs::path& bin, int frame,
                          const GridSpec& grid) {
    FrameRelease r;
    r.frame = frame;
    const std::vector<std::uint8_t> ours = ScanOccupancy(seq, frame, grid);
    const std::vector<std::uint8_t> file = io::ReadVoxelBits(bin, grid);
    for (const std::uint8_t v : ours) r.occupied += v;
    if (r.occupied == 0) return r;
    r.differ = Differ(file, ours);
    r.differ_shifted = Differ(file, ShiftUpOneVoxel(ours));
    const long long tolerance = r.occupied / 1000;
    const bool as_is = r.differ <= tolerance, shifted = r.differ_shifted <= tolerance;
    r.release = as_is && !shifted   ? VoxelRelease::kCurrent
                : shifted && !as_is ? VoxelRelease::kShifted
                : as_is             ? VoxelRelease::kUnchecked  // both: the frame cannot tell
                                    : VoxelRelease::kUnmatched;
    return r;
}

VoxelRelease Combine(const std::vector<FrameRelease>& frames) {
    bool current = false, shifted = false, unmatched = false;
    for (const FrameRelease& f : frames) {
        current |= f.release == VoxelRelease::kCurrent;
        shifted |= f.release == VoxelRelease::kShifted;
        unmatched |= f.release == VoxelRelease::kUnmatched;
    }
    if (current && shifted) return VoxelRelease::kMixed;
    if (shifted) return VoxelRelease::kShifted;
    if (unmatched) return VoxelRelease::kUnmatched;
    return current ? VoxelRelease::kCurrent : VoxelRelease::kUnchecked;
}

}  // namespace

ReleaseCheck CheckVoxelRelease(const io::KittiSequence& seq, const fs::path& voxels,
                               int max_frames) {
    ReleaseCheck check;
    std::vector<int> frames;
    for (const int f : io::ListFrames(voxels, ".bin"))
        if (f < seq.NumScans()) frames.push_back(f);
    if (frames.empty() || max_frames <= 0) return check;
    const GridSpec grid = io::GridOfVoxelDir(voxels);
    std::vector<std::size_t> picks;
    const std::size_t n = frames.size(), m = std::min(n, static_cast<std::size_t>(max_frames));
    for (std::size_t i = 0; i < m; ++i) picks.push_back(m == 1 ? 0 : i * (n - 1) / (m - 1));
    picks.erase(std::unique(picks.begin(), picks.end()), picks.end());
    for (const std::size_t i : picks)
        check.frames.push_back(
            CompareFrame(seq, voxels / (io::FrameName(frames[i]) + ".bin"), frames[i], grid));
    check.release = Combine(check.frames);
    return check;
}

std::string ReleaseCheck::Describe(const fs::path& voxels) const {
    std::string counts;
    for (const FrameRelease& f : frames)
        counts += Str(counts.empty() ? "" : "; ", "frame ", f.frame, ": of ", f.occupied,
                      " voxels of its scan, ", f.differ, " differ as stored, ", f.differ_shifted,
                      " after a one-voxel shift");
    const std::string where = voxels.string();
    switch (release) {
        case VoxelRelease::kCurrent:
            return Str(where, ": the current voxel release (each .bin is its scan voxelized; ",
                       counts, ")");
        case VoxelRelease::kShifted:
            return Str(where,
                       ": the pre-2020-08 SemanticKITTI voxels (shifted up one voxel; "
                       "semantic-kitti-api #49): download data_odometry_voxels again or make "
                       "them with `occnl voxelize` (",
                       counts, ")");
        case VoxelRelease::kMixed:
            return Str(where,
                       ": some frames are the pre-2020-08 voxels shifted up one voxel "
                       "(semantic-kitti-api #49), some are not: a folder of two releases (",
                       counts, ")");
        case VoxelRelease::kUnmatched:
            return Str(where,
                       ": the .bin files are not their scans voxelized, shifted or not (another "
                       "voxelizer, grid or calibration?; ",
                       counts, ")");
        case VoxelRelease::kUnchecked:
            break;
    }
    return Str(where, ": voxel release not checked (no frame with a .bin, a scan and points",
               counts.empty() ? "" : "; ", counts, ")");
}

void RefuseShiftedVoxels(const io::KittiSequence& seq, const fs::path& voxels, bool allow) {
    if (allow) return;
    const ReleaseCheck c = CheckVoxelRelease(seq, voxels);
    if (c.release == VoxelRelease::kShifted || c.release == VoxelRelease::kMixed)
        Fail(c.Describe(voxels), "; --allow-shifted-voxels reads them anyway");
}

}  // namespace occ::fusion
