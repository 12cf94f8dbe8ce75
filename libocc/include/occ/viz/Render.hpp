#pragma once

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "occ/core/ClassTable.hpp"
#include "occ/core/GridSpec.hpp"
#include "occ/pack/FrameFile.hpp"

namespace occ::viz {

/// The class-distribution figure of the paper: for each series (e.g. one per noise rate), the
/// fraction of evaluated voxels of each of the 20 categories, as grouped bars on a log scale,
/// drawn with OpenCV and written as PNG (atomically). Class colours label the x axis.
void PlotClassDistribution(const std::vector<std::pair<std::string, pack::ClassCounts>>& series,
                           const ClassTable& classes, const std::filesystem::path& png,
                           const std::string& title);

/// A bird's-eye view of one frame of train ids (0..19, 255): each column (i, j) shows the class
/// colour of its highest occupied voxel; empty evaluated columns are dark grey, columns with
/// nothing evaluated black. x (forward) points up, y (left) to the left. `scale` pixels per voxel.
void RenderBirdsEye(const std::vector<std::uint8_t>& labels, const GridSpec& grid,
                    const ClassTable& classes, const std::filesystem::path& png, int scale = 3);

}  // namespace occ::viz
