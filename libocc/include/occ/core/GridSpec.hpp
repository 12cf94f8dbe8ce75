#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <optional>
#include <string>

namespace occ {

/// Integer voxel coordinates (i along x, j along y, k along z).
using VoxelIndex = std::array<int, 3>;

/// A regular voxel grid in a sensor frame: origin of voxel (0,0,0)'s lower corner, cubic voxel size
/// and dimensions. SemanticKITTI's grid is 256 x 256 x 32 at 0.2 m from (0, -25.6, -2) in the
/// velodyne frame of the frame's own scan; any other grid is allowed and must be recorded in every
/// artefact. All arithmetic is float32, exactly as the official voxelizer does it.
struct GridSpec {
    Eigen::Vector3f origin{0.0f, -25.6f, -2.0f};  ///< metres, lower corner of voxel (0,0,0)
    float voxel_size = 0.2f;                      ///< metres, edge of a cubic voxel
    std::array<int, 3> dims{256, 256, 32};        ///< voxels along x, y, z

    /// The SemanticKITTI SSC grid.
    static GridSpec SemanticKitti() { return GridSpec{}; }

    /// Throws occ::Error unless dims are positive, the voxel size is positive and finite.
    void Validate() const;

    std::int64_t NumVoxels() const { return std::int64_t{dims[0]} * dims[1] * dims[2]; }
    /// Bytes of a 1-bit-per-voxel packed file (`.bin`, `.invalid`, `.occluded`).
    std::size_t PackedBytes() const { return static_cast<std::size_t>((NumVoxels() + 7) / 8); }

    /// Linear file index n = (i * Ny + j) * Nz + k (C order [x][y][z], z fastest).
    std::int64_t Linear(int i, int j, int k) const {
        return (std::int64_t{i} * dims[1] + j) * dims[2] + k;
    }
    std::int64_t Linear(const VoxelIndex& v) const { return Linear(v[0], v[1], v[2]); }
    /// Inverse of Linear; n must be in [0, NumVoxels()).
    VoxelIndex Unravel(std::int64_t n) const;
    bool Contains(const VoxelIndex& v) const {
        return v[0] >= 0 && v[1] >= 0 && v[2] >= 0 && v[0] < dims[0] && v[1] < dims[1] &&
               v[2] < dims[2];
    }

    /// The voxel holding point p (grid frame, metres): floor((p - origin) / voxel_size) per axis in
    /// float32. Returns nullopt for points outside the grid (upper faces are outside) or
    /// non-finite.
    std::optional<VoxelIndex> VoxelOf(const Eigen::Vector3f& p) const;
    /// Centre of voxel v in the grid frame: origin + (v + 0.5) * voxel_size, float32.
    Eigen::Vector3f Center(const VoxelIndex& v) const;

    bool operator==(const GridSpec& o) const {
        return origin == o.origin && voxel_size == o.voxel_size && dims == o.dims;
    }
    bool operator!=(const GridSpec& o) const { return !(*this == o); }

    /// "256x256x32 @ 0.2 m from (0, -25.6, -2)".
    std::string Describe() const;
};

}  // namespace occ
