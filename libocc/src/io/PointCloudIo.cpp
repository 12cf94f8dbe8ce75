#include "occ/io/PointCloudIo.hpp"

#include <cfloat>
#include <cmath>

#include "occ/core/ClassTable.hpp"
#include "occ/core/Error.hpp"
#include "occ/io/Files.hpp"

namespace occ::io {

namespace {

void CheckFinite(const float* values, std::size_t count, const fs::path& path) {
    // A branch-free pass first (it vectorises): |v| <= FLT_MAX is false exactly for NaN and inf.
    bool all_finite = true;
    for (std::size_t n = 0; n < count; ++n) all_finite &= std::abs(values[n]) <= FLT_MAX;
    if (all_finite) return;
    for (std::size_t n = 0; n < count; ++n) {
        if (!std::isfinite(values[n])) {
            static const char* kField[] = {"x", "y", "z", "remission"};
            Fail(ShortPath(path), ": point ", n / 4, " has a non-finite ", kField[n % 4], " (",
                 values[n], ")");
        }
    }
}

}  // namespace

PointMatrix ReadVelodyne(const fs::path& path) {
    PointMatrix points;
    ReadSized(path, 4 * sizeof(float), "4 float32 per point", [&](std::size_t bytes) -> void* {
        points.resize(static_cast<Eigen::Index>(bytes / (4 * sizeof(float))), 4);
        return points.data();
    });
    CheckFinite(points.data(), static_cast<std::size_t>(points.size()), path);
    return points;
}

void WriteVelodyne(const fs::path& path, const PointMatrix& points) {
    CheckFinite(points.data(), static_cast<std::size_t>(points.size()), path);
    WriteAtomic(path, points.data(), static_cast<std::size_t>(points.size()) * sizeof(float));
}

std::vector<std::uint32_t> ReadPointLabels(const fs::path& path, long expected_points,
                                           const fs::path& scan_path) {
    std::vector<std::uint32_t> labels = ReadArray<std::uint32_t>(path, 1, "uint32 per point");
    if (expected_points >= 0 && labels.size() != static_cast<std::size_t>(expected_points)) {
        Fail(ShortPath(path), ": ", labels.size(), " labels but ",
             scan_path.empty() ? std::string("the scan") : ShortPath(scan_path), " has ",
             expected_points, " points");
    }
    return labels;
}

void CheckPointLabels(const std::vector<std::uint32_t>& labels, const ClassTable& classes,
                      const fs::path& path) {
    for (std::size_t n = 0; n < labels.size(); ++n) {
        const std::uint16_t raw = SemanticOf(labels[n]);
        if (!classes.IsKnown(raw)) {
            Fail(ShortPath(path), ": point ", n, " has unknown semantic id ", raw, " (label 0x",
                 std::hex, labels[n], ")");
        }
    }
}

void WritePointLabels(const fs::path& path, const std::vector<std::uint32_t>& labels) {
    WriteAtomic(path, labels.data(), labels.size() * sizeof(std::uint32_t));
}

}  // namespace occ::io
