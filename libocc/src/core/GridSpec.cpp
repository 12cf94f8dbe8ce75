#include "occ/core/GridSpec.hpp"

#include <cmath>

#include "occ/core/Error.hpp"

namespace occ {

void GridSpec::Validate() const {
    if (!(voxel_size > 0.0f) || !std::isfinite(voxel_size)) {
        Fail("grid: voxel size must be positive and finite, got ", voxel_size);
    }
    for (int a = 0; a < 3; ++a) {
        if (dims[static_cast<std::size_t>(a)] <= 0) {
            Fail("grid: dimension ", a, " must be positive, got ",
                 dims[static_cast<std::size_t>(a)]);
        }
        if (!std::isfinite(origin[a])) Fail("grid: origin must be finite");
    }
    if (NumVoxels() > (std::int64_t{1} << 34)) Fail("grid: ", Describe(), " is too large");
}

VoxelIndex GridSpec::Unravel(std::int64_t n) const {
    const int k = static_cast<int>(n % dims[2]);
    const std::int64_t ij = n / dims[2];
    return {static_cast<int>(ij / dims[1]), static_cast<int>(ij % dims[1]), k};
}

std::optional<VoxelIndex> GridSpec::VoxelOf(const Eigen::Vector3f& p) const {
    VoxelIndex v{};
    for (int a = 0; a < 3; ++a) {
        // Official voxelizer: floor((p - origin) / resolution), all in float32.
        const float f = std::floor((p[a] - origin[a]) / voxel_size);
        // Also rejects NaN (every comparison with NaN is false).
        if (!(f >= 0.0f && f < static_cast<float>(dims[static_cast<std::size_t>(a)]))) {
            return std::nullopt;
        }
        v[static_cast<std::size_t>(a)] = static_cast<int>(f);
    }
    return v;
}

Eigen::Vector3f GridSpec::Center(const VoxelIndex& v) const {
    return {origin[0] + (static_cast<float>(v[0]) + 0.5f) * voxel_size,
            origin[1] + (static_cast<float>(v[1]) + 0.5f) * voxel_size,
            origin[2] + (static_cast<float>(v[2]) + 0.5f) * voxel_size};
}

std::string GridSpec::Describe() const {
    return Str(dims[0], "x", dims[1], "x", dims[2], " @ ", voxel_size, " m from (", origin[0], ", ",
               origin[1], ", ", origin[2], ")");
}

}  // namespace occ
