// The entry point of the plug-in module occnl-viz.so: the back end's functions behind a table,
// each catching what it throws (see viz/Backend.hpp).
#include <exception>

#include "occ/core/Version.hpp"
#include "viz/Backend.hpp"

namespace occ::viz::plugin {
namespace {

template <typename F>
std::string Guard(F&& work) noexcept {
    try {
        work();
        return {};
    } catch (const std::exception& e) {
        return e.what()[0] == '\0' ? std::string("viz: unknown error") : std::string(e.what());
    } catch (...) {
        return "viz: unknown error";
    }
}

const Table kTable{
    kAbi,
    Version(),
    GitCommit(),
    [](const std::filesystem::path& path, const std::vector<fusion::FusedPoint>& points) {
        return Guard([&] { backend::WriteLabelledPcd(path, points); });
    },
    [](const std::filesystem::path& path, std::vector<fusion::FusedPoint>* points) {
        return Guard([&] { *points = backend::ReadLabelledPcd(path); });
    },
    [](const std::vector<std::uint8_t>& labels, const GridSpec& grid, const ClassTable& classes,
       const std::filesystem::path& path, std::size_t* faces) {
        return Guard([&] { *faces = backend::WriteVoxelMesh(labels, grid, classes, path); });
    },
    [](const std::vector<std::pair<std::string, pack::ClassCounts>>& series,
       const ClassTable& classes, const std::filesystem::path& png, const std::string& title) {
        return Guard([&] { backend::PlotClassDistribution(series, classes, png, title); });
    },
    [](const std::vector<std::uint8_t>& labels, const GridSpec& grid, const ClassTable& classes,
       const std::filesystem::path& png, int scale) {
        return Guard([&] { backend::RenderBirdsEye(labels, grid, classes, png, scale); });
    },
    [](const std::vector<LineSeries>& series, const std::string& x_label,
       const std::string& y_label, const std::string& title, const std::filesystem::path& png) {
        return Guard([&] { backend::PlotLines(series, x_label, y_label, title, png); });
    },
    [](const std::vector<std::string>& groups, const std::vector<std::string>& names,
       const std::vector<std::vector<double>>& values, const std::string& y_label,
       const std::string& title, const std::filesystem::path& png) {
        return Guard([&] { backend::PlotGroupedBars(groups, names, values, y_label, title, png); });
    },
    [](const std::vector<std::string>& rows, const std::vector<std::string>& cols,
       const std::vector<std::vector<double>>& counts, const std::string& row_label,
       const std::string& col_label, const std::string& title, const std::filesystem::path& png) {
        return Guard(
            [&] { backend::PlotHeatmap(rows, cols, counts, row_label, col_label, title, png); });
    },
    [](const io::RgbImage& photo, const std::vector<std::uint8_t>& pixels,
       const ClassTable& classes, double alpha, const std::string& caption,
       const std::filesystem::path& png) {
        return Guard(
            [&] { backend::RenderCameraOverlay(photo, pixels, classes, alpha, caption, png); });
    },
};

}  // namespace
}  // namespace occ::viz::plugin

extern "C" __attribute__((visibility("default"))) const occ::viz::plugin::Table*
occnl_viz_plugin() {
    return &occ::viz::plugin::kTable;
}
