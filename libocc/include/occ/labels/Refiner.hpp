#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "occ/core/ClassTable.hpp"
#include "occ/core/GridSpec.hpp"
#include "occ/fusion/FusionConfig.hpp"
#include "occ/fusion/ScanStore.hpp"
#include "occ/io/KittiSequence.hpp"
#include "occ/io/VoxelIo.hpp"
#include "occ/labels/Scpnet.hpp"

namespace occ::labels {

/// Which voxels count as dynamic and how the current instance mask is built (protocol page).
enum class RefineMode {
    kMoving,  ///< dynamic = raw moving ids 252-259; one box per instance (full 32-bit point label)
    kScpnet   ///< SCPNet's released rectification (labels/Scpnet.hpp), quirks included
};

/// Ground-truth refinement settings (paper III-B, "following SCPNet").
struct RefineConfig {
    RefineMode mode = RefineMode::kMoving;
    /// Where removed voxels go: false -> empty (label 0); true -> ignored (label 0 and the
    /// `.invalid` bit set, since 255 is a real raw class id, moving-motorcyclist).
    bool fill_ignore = false;
    int margin = 0;       ///< voxels added on every side of each instance box (moving only)
    int mask_scans = 0;   ///< following scans whose points also build the mask M_t
    ScpnetQuirks scpnet;  ///< the released code's quirks kept (scpnet only)

    /// The protocol's defaults for a mode: moving fills 0 with the current scan alone; scpnet
    /// fills ignore with 4 following scans and every quirk, as released.
    static RefineConfig Defaults(RefineMode mode);
};

/// What a refinement removed in one frame.
struct RefineReport {
    int frame = 0;
    std::int64_t removed = 0;                         ///< voxels removed
    std::map<std::uint16_t, std::int64_t> per_class;  ///< raw id -> voxels removed
    int boxes = 0;                                    ///< instance boxes in M_t
};

/// An inclusive voxel box.
struct VoxelBox {
    VoxelIndex lo{0, 0, 0};
    VoxelIndex hi{-1, -1, -1};
    bool Contains(int i, int j, int k) const {
        return i >= lo[0] && i <= hi[0] && j >= lo[1] && j <= hi[1] && k >= lo[2] && k <= hi[2];
    }
};

/// The current instance mask M_t of the moving mode: one inclusive voxel box per moving instance
/// (full 32-bit point label), grown by `margin` and clipped to the grid. `scans` are the current
/// scan first, then the following ones, with their transforms into the frame.
std::vector<VoxelBox> InstanceBoxes(const std::vector<const fusion::FilteredScan*>& scans,
                                    const std::vector<Eigen::Matrix4f>& transforms,
                                    const GridSpec& grid, const ClassTable& classes,
                                    const RefineConfig& config);

/// Refines `frame` in place with the moving mode: every voxel with a moving label outside every box
/// of M_t becomes empty (or ignored). Other voxels are never touched. (The scpnet mode works on
/// the raw scans: RefineScpnet.)
RefineReport Refine(VoxelFrame& frame, const std::vector<const fusion::FilteredScan*>& scans,
                    const std::vector<Eigen::Matrix4f>& transforms, const GridSpec& grid,
                    const ClassTable& classes, const RefineConfig& config);

/// SCPNet's rectification of frame `frame_index` of `seq` (ScpnetFusePoints + ScpnetRectify on the
/// completion train ids): each voxel it sets to ignore becomes label 0, with the `.invalid` bit
/// when filling ignore. Voxels that were ignored already are not touched. `poses`:
/// ScpnetPoses(seq), read once per sequence (empty: read now).
RefineReport RefineScpnet(VoxelFrame& frame, const io::KittiSequence& seq, int frame_index,
                          const GridSpec& grid, const ClassTable& classes,
                          const RefineConfig& config,
                          const std::vector<Eigen::Matrix4f>& poses = {});

const char* ToString(RefineMode mode);
/// "moving" or "scpnet"; throws occ::Error otherwise.
RefineMode ParseRefineMode(const std::string& text);

}  // namespace occ::labels
