#pragma once

#include <filesystem>
#include <vector>

#include "occ/fusion/Fuser.hpp"

namespace occ::viz {

/// Writes a fused, labelled cloud as a binary PCD (pcl::PointXYZL: the label field holds the full
/// SemanticKITTI label, raw semantic id in the low 16 bits and instance id in the high 16), to a
/// temporary name then renamed. Throws occ::Error naming the file on failure.
void WriteLabelledPcd(const std::filesystem::path& path,
                      const std::vector<fusion::FusedPoint>& points);

/// Reads such a PCD back (for tests and tools).
std::vector<fusion::FusedPoint> ReadLabelledPcd(const std::filesystem::path& path);

}  // namespace occ::viz
