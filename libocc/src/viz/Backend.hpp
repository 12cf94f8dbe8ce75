#pragma once
// The viz back end: the code that includes PCL, OpenCV and assimp. It is built into the plug-in
// module occnl-viz.so only; programs reach it through the functions of occ/viz/*.hpp, which load
// the module at first use (src/viz/Viz.cpp), so that commands that draw nothing never load the
// viz libraries (about 180 shared objects, most of a process's start-up).
#include <cstddef>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "occ/viz/Mesh.hpp"
#include "occ/viz/PcdExport.hpp"
#include "occ/viz/Render.hpp"

namespace occ::viz::backend {

void WriteLabelledPcd(const std::filesystem::path& path,
                      const std::vector<fusion::FusedPoint>& points);
std::vector<fusion::FusedPoint> ReadLabelledPcd(const std::filesystem::path& path);
std::size_t WriteVoxelMesh(const std::vector<std::uint8_t>& labels, const GridSpec& grid,
                           const ClassTable& classes, const std::filesystem::path& path);
void PlotClassDistribution(const std::vector<std::pair<std::string, pack::ClassCounts>>& series,
                           const ClassTable& classes, const std::filesystem::path& png,
                           const std::string& title);
void RenderBirdsEye(const std::vector<std::uint8_t>& labels, const GridSpec& grid,
                    const ClassTable& classes, const std::filesystem::path& png, int scale);
void PlotLines(const std::vector<LineSeries>& series, const std::string& x_label,
               const std::string& y_label, const std::string& title,
               const std::filesystem::path& png);
void RenderCameraOverlay(const io::RgbImage& photo, const std::vector<std::uint8_t>& pixel_classes,
                         const ClassTable& classes, double alpha, const std::string& caption,
                         const std::filesystem::path& png);
void PlotGroupedBars(const std::vector<std::string>& groups, const std::vector<std::string>& series,
                     const std::vector<std::vector<double>>& values, const std::string& y_label,
                     const std::string& title, const std::filesystem::path& png);
void PlotHeatmap(const std::vector<std::string>& rows, const std::vector<std::string>& cols,
                 const std::vector<std::vector<double>>& counts, const std::string& row_label,
                 const std::string& col_label, const std::string& title,
                 const std::filesystem::path& png);

}  // namespace occ::viz::backend

namespace occ::viz::plugin {

/// Bumped whenever Table changes; the loader refuses a module built with another value.
inline constexpr int kAbi = 3;
/// The module's one exported symbol: `const Table* occnl_viz_plugin()`.
inline constexpr const char* kEntry = "occnl_viz_plugin";

/// The module's functions. Each returns "" on success and the error's message otherwise, so that
/// no exception crosses the module boundary.
struct Table {
    int abi;
    const char* version;  ///< occ::Version() of the module's build
    const char* commit;   ///< occ::GitCommit() of the module's build
    std::string (*write_pcd)(const std::filesystem::path&, const std::vector<fusion::FusedPoint>&);
    std::string (*read_pcd)(const std::filesystem::path&, std::vector<fusion::FusedPoint>*);
    std::string (*write_mesh)(const std::vector<std::uint8_t>&, const GridSpec&, const ClassTable&,
                              const std::filesystem::path&, std::size_t*);
    std::string (*plot_class_distribution)(
        const std::vector<std::pair<std::string, pack::ClassCounts>>&, const ClassTable&,
        const std::filesystem::path&, const std::string&);
    std::string (*render_birds_eye)(const std::vector<std::uint8_t>&, const GridSpec&,
                                    const ClassTable&, const std::filesystem::path&, int);
    std::string (*plot_lines)(const std::vector<LineSeries>&, const std::string&,
                              const std::string&, const std::string&, const std::filesystem::path&);
    std::string (*plot_grouped_bars)(const std::vector<std::string>&,
                                     const std::vector<std::string>&,
                                     const std::vector<std::vector<double>>&, const std::string&,
                                     const std::string&, const std::filesystem::path&);
    std::string (*plot_heatmap)(const std::vector<std::string>&, const std::vector<std::string>&,
                                const std::vector<std::vector<double>>&, const std::string&,
                                const std::string&, const std::string&,
                                const std::filesystem::path&);
    std::string (*render_camera)(const io::RgbImage&, const std::vector<std::uint8_t>&,
                                 const ClassTable&, double, const std::string&,
                                 const std::filesystem::path&);
};

}  // namespace occ::viz::plugin
