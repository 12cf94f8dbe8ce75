#pragma once

#include <string>

#include "occ/core/GridSpec.hpp"

namespace occ::fusion {

/// How `.occluded` and `.invalid` are computed.
enum class MaskMode {
    kOfficial,  ///< the official voxelizer's ray casting, cache and visiting order included
                ///< (bit-exact)
    kGeometric  ///< an independent per-voxel visibility test: no cache, no boundary quirks
};

/// Everything that decides a fused voxel frame. Defaults are the official SemanticKITTI voxelizer
/// settings (shared/spec/semantickitti.md section 4) with the `mild` window.
struct FusionConfig {
    GridSpec grid;            ///< the voxel grid in the anchor scan's velodyne frame
    float min_range = 2.5f;   ///< metres; closer points (in their own scan's frame) are dropped
    float max_range = 70.0f;  ///< metres; farther points are dropped
    bool ego_filter = true;   ///< drop points with -2 < x < 3 and |y| < 2 (the ego car)
    int past = 0;             ///< scans before the anchor fused into the labels
    int future = 70;          ///< scans after the anchor fused into the labels
    int dilate = 0;           ///< steps of 6-connected dilation of dynamic voxels (severe: 1)
    MaskMode masks = MaskMode::kOfficial;
    int stride = 5;  ///< voxel frames are scans 0, stride, 2 * stride, ...

    /// Throws occ::Error naming the field on nonsense values.
    void Validate() const;
    /// "past=70 future=70 dilate=1 masks=official range=[2.5,70] grid=..." for reports.
    std::string Describe() const;
};

/// The trailing presets of the benchmark (protocol page): `mild` (0 past, 70 future), `moderate`
/// (70 past, 70 future), `severe` (moderate + one dilation step). Read from
/// libocc/data/trailing-presets.yaml; throws occ::Error for unknown names.
FusionConfig TrailingPreset(const std::string& name, FusionConfig base = {});

const char* ToString(MaskMode mode);
/// "official" or "geometric"; throws occ::Error otherwise.
MaskMode ParseMaskMode(const std::string& text);

}  // namespace occ::fusion
