#pragma once

// SCPNet's released label rectification (Codes-for-SCPNet c0f55fa, "dataloader with label
// rectification/"), transcribed step by step: what `occnl refine --mode scpnet` does. Each of the
// released code's quirks is kept by default and can be switched off by name (docs/voxelization.md).
#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "occ/core/ClassTable.hpp"
#include "occ/core/GridSpec.hpp"
#include "occ/io/KittiSequence.hpp"

namespace occ::labels {

/// The released procedure's departures from the evident intent, each on by default.
struct ScpnetQuirks {
    /// `slab`: a dynamic class with no point in its voxels indexes the grid with a 0/1 integer
    /// array (dataset_semantickitti.py label_rectification, `voxel_label[pos_to_remove] = 255`),
    /// which sets the slab x = 0 to ignore, and x = 1 too when the class has voxels. Off: every
    /// voxel of that class becomes ignore (it lies outside every box, there being none).
    bool slab = true;
    /// `exclusive-bounds`: boxes are [min, max) in voxel indices (`mask[x_min:x_max, ...]`), so a
    /// box one voxel thick on an axis is empty. Off: [min, max].
    bool exclusive_bounds = true;
    /// `scpnet-grid`: a point's voxel comes from SCPNet's fixed volume [0, 51.2] x [-25.6, 25.6] x
    /// [-2, 4.4] with cells of extent / (dims - 1), points outside cut and coordinates clipped
    /// (voxel_dataset.__getitem__). Off: the grid's own voxel (0.2 m cells, outside points
    /// dropped).
    bool scpnet_grid = true;
    /// `semantic-groups`: a box per raw semantic id (the label's low 16 bits; pc_dataset.py
    /// `instance_label & 0xFFFF`), so all cars of a scan share one box. Off: a box per instance
    /// (the full 32-bit label).
    bool semantic_groups = true;
};

/// The quirk names, for --scpnet-off and messages: slab, exclusive-bounds, scpnet-grid,
/// semantic-groups.
const std::vector<std::string>& ScpnetQuirkNames();
/// The quirks with those named in `off` switched off; throws occ::Error naming an unknown one.
ScpnetQuirks ScpnetQuirksWithout(const std::vector<std::string>& off);

/// SCPNet's dynamic classes in train ids: car, truck, other-vehicle, person, bicyclist,
/// motorcyclist.
inline constexpr std::uint8_t kScpnetDynamic[] = {1, 4, 5, 6, 7, 8};
/// SCPNet's number of following scans fused with the current one.
inline constexpr int kScpnetFollowingScans = 4;

/// The points SCPNet's loader rectifies frame `frame` with: the current scan as read, then scans
/// frame+1 .. frame+`following` (those below the number of scans), each moved into the current
/// scan's velodyne frame as `fuse_multi_scan` does (float32 poses from inv(Tr) P Tr in float64,
/// float32 products in the released order). No range or ego filter. `labels` are the full 32-bit
/// point labels.
struct ScpnetPoints {
    std::vector<float> xyz;  // 3 per point
    std::vector<std::uint32_t> labels;
};
ScpnetPoints ScpnetFusePoints(const io::KittiSequence& seq, int frame,
                              int following = kScpnetFollowingScans);
/// The same with the sequence's SCPNet poses read once (ScpnetPoses), for many frames.
ScpnetPoints ScpnetFusePoints(const io::KittiSequence& seq,
                              const std::vector<Eigen::Matrix4f>& poses, int frame,
                              int following = kScpnetFollowingScans);
/// pc_dataset.py's poses: inv(Tr) P Tr from poses.txt and calib.txt read in float64, then float32.
std::vector<Eigen::Matrix4f> ScpnetPoses(const io::KittiSequence& seq);

/// The rectification on train ids (the completion LUT of the voxel labels: raw 0 -> 0, ids mapped
/// to 0 -> 255, others -> train id), in place. Voxels it sets to ignore become 255. `grid` must be
/// the frame's; with the `scpnet-grid` quirk its volume is SCPNet's (exactly the released numbers
/// for SemanticKITTI's grid, the same construction from the grid's extent for others).
void ScpnetRectify(std::vector<std::uint8_t>& train, const ScpnetPoints& points,
                   const GridSpec& grid, const ScpnetQuirks& quirks = {});

/// The completion LUT of pc_dataset.py: raw 0 -> 0, raw ids whose learning_map is 0 -> 255,
/// others -> their train id.
std::vector<std::uint8_t> CompletionTrainIds(const std::vector<std::uint16_t>& raw,
                                             const ClassTable& classes);

}  // namespace occ::labels
