#pragma once

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "occ/core/ClassTable.hpp"
#include "occ/core/GridSpec.hpp"
#include "occ/io/Png.hpp"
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

/// A voxel frame over its photograph: `pixel_classes` (train ids per pixel of `photo`, row-major;
/// 255 = nothing visible, as camera::VisibleVoxelClasses gives) blended over the photo with weight
/// `alpha` per class colour, then a strip below with `caption` and a legend of the classes shown.
/// The top photo.height rows hold the blend: round(alpha * colour + (1 - alpha) * photo) where a
/// class is visible, the photo elsewhere. Written as PNG (atomically).
void RenderCameraOverlay(const io::RgbImage& photo, const std::vector<std::uint8_t>& pixel_classes,
                         const ClassTable& classes, double alpha, const std::string& caption,
                         const std::filesystem::path& png);

/// One named series of a line plot: y values at x positions (NaN: no point).
struct LineSeries {
    std::string name;
    std::vector<double> x, y;
    bool dashed = false;  ///< drawn dashed (the paper's numbers beside ours)
    int colour = -1;      ///< series sharing a colour index share the colour (-1: its own)
};

/// A line plot (points joined, one colour per series, a legend), y from 0 to the largest value
/// rounded up, written as PNG (atomically).
void PlotLines(const std::vector<LineSeries>& series, const std::string& x_label,
               const std::string& y_label, const std::string& title,
               const std::filesystem::path& png);

/// Grouped bars: for each group (e.g. a class) one bar per series (e.g. a method), linear y from
/// 0, written as PNG (atomically). values[s][g].
void PlotGroupedBars(const std::vector<std::string>& groups, const std::vector<std::string>& series,
                     const std::vector<std::vector<double>>& values, const std::string& y_label,
                     const std::string& title, const std::filesystem::path& png);

/// A count matrix as a heat map on a log scale (counts[r][c] >= 0; 0 drawn white, the colours
/// from 1 to the largest count by decade, with a colour bar), row labels down the left, column
/// labels along the bottom, written as PNG (atomically). For transition matrices: rows clean,
/// columns noisy.
void PlotHeatmap(const std::vector<std::string>& rows, const std::vector<std::string>& cols,
                 const std::vector<std::vector<double>>& counts, const std::string& row_label,
                 const std::string& col_label, const std::string& title,
                 const std::filesystem::path& png);

}  // namespace occ::viz
