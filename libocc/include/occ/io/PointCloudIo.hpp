#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <vector>

namespace occ {

/// N x 4 float32 points (x, y, z in metres, remission), row-major: the memory layout of a velodyne
/// `.bin` file. Velodyne frame: x forward, y left, z up.
using PointMatrix = Eigen::Matrix<float, Eigen::Dynamic, 4, Eigen::RowMajor>;

/// Low 16 bits of a point label: the raw semantic id.
inline std::uint16_t SemanticOf(std::uint32_t label) {
    return static_cast<std::uint16_t>(label & 0xFFFFu);
}
/// High 16 bits of a point label: the instance id (0 = no instance).
inline std::uint16_t InstanceOf(std::uint32_t label) {
    return static_cast<std::uint16_t>(label >> 16);
}
/// Packs a raw semantic id and an instance id into a point label.
inline std::uint32_t MakeLabel(std::uint16_t semantic, std::uint16_t instance) {
    return (std::uint32_t{instance} << 16) | semantic;
}

class ClassTable;

}  // namespace occ

namespace occ::io {

namespace fs = std::filesystem;

/// Reads a velodyne `.bin` scan. Throws occ::Error naming the file when its size is not a multiple
/// of 16 bytes, or naming the point when a coordinate or remission is NaN or infinite.
PointMatrix ReadVelodyne(const fs::path& path);
/// Writes a scan atomically. Throws occ::Error on non-finite values (naming the point).
void WriteVelodyne(const fs::path& path, const PointMatrix& points);

/// Reads a point `.label` file (uint32 per point). When `expected_points` >= 0 the count must match
/// (the message names `scan_path`, the scan it belongs to).
std::vector<std::uint32_t> ReadPointLabels(const fs::path& path, long expected_points = -1,
                                           const fs::path& scan_path = {});
/// When `classes` is given, every semantic id must be in the class table; throws naming the point.
void CheckPointLabels(const std::vector<std::uint32_t>& labels, const ClassTable& classes,
                      const fs::path& path);
void WritePointLabels(const fs::path& path, const std::vector<std::uint32_t>& labels);

}  // namespace occ::io
