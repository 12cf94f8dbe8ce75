#pragma once

#include <filesystem>
#include <vector>

#include "occ/core/ClassTable.hpp"
#include "occ/core/GridSpec.hpp"

namespace occ::viz {

/// Writes the occupied voxels (train ids 1..19) of a frame as a coloured surface mesh through
/// assimp: one quad (two triangles) per voxel face that borders a non-occupied voxel, vertex
/// colours from the class table, coordinates in metres in the grid's frame. The format follows the
/// file extension: .ply (binary PLY), .glb (binary glTF 2) or .gltf. Returns the faces written.
std::size_t WriteVoxelMesh(const std::vector<std::uint8_t>& labels, const GridSpec& grid,
                           const ClassTable& classes, const std::filesystem::path& path);

}  // namespace occ::viz
