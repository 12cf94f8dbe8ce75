// The light side of viz: the functions of occ/viz/*.hpp, forwarding to the plug-in module
// occnl-viz.so, loaded with dlopen at first use (viz/Backend.hpp says why).
#include <dlfcn.h>

#include <cstdlib>
#include <cstring>
#include <mutex>
#include <string>
#include <vector>

#include "occ/core/DataPath.hpp"
#include "occ/core/Error.hpp"
#include "occ/core/Version.hpp"
#include "occ/viz/Plugin.hpp"
#include "viz/Backend.hpp"

namespace occ::viz {

namespace fs = std::filesystem;

namespace {

struct Loaded {
    fs::path path;
    const plugin::Table* table = nullptr;
};

Loaded Load() {
    std::vector<fs::path> tried;
    const char* env = std::getenv("OCCNL_VIZ_PLUGIN");
    if (env != nullptr && *env != '\0') {
        tried.emplace_back(env);
    } else {
        if (const fs::path lib = InstalledLibDir(); !lib.empty())
            tried.push_back(lib / "occnl-viz.so");
        tried.emplace_back(OCCNL_VIZ_BUILD_PLUGIN);
        tried.emplace_back(OCCNL_VIZ_INSTALL_PLUGIN);
    }
    for (const fs::path& path : tried) {
        std::error_code ec;
        if (!fs::is_regular_file(path, ec)) continue;
        void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
        if (handle == nullptr) {
            const char* why = dlerror();
            Fail(path.string(), ": cannot load the viz plug-in: ", why ? why : "unknown error");
        }
        using Entry = const plugin::Table* (*)();
        auto entry = reinterpret_cast<Entry>(dlsym(handle, plugin::kEntry));
        if (entry == nullptr)
            Fail(path.string(), ": not an OccNL viz plug-in (no ", plugin::kEntry, ")");
        const plugin::Table* table = entry();
        if (table->abi != plugin::kAbi || std::strcmp(table->version, Version()) != 0 ||
            std::strcmp(table->commit, GitCommit()) != 0) {
            Fail(path.string(), ": viz plug-in from another build (OccNL ", table->version,
                 ", commit ", table->commit, ", interface ", table->abi,
                 "); this program is OccNL ", Version(), ", commit ", GitCommit(), ", interface ",
                 plugin::kAbi, ": rebuild, or set OCCNL_VIZ_PLUGIN to the matching occnl-viz.so");
        }
        return {path, table};
    }
    std::string list;
    for (const fs::path& path : tried) list += (list.empty() ? "" : ", ") + path.string();
    Fail("the viz plug-in (needed to write PNG, PCD and mesh files) was not found (looked for ",
         list, "); build the target occnl_viz_plugin or set OCCNL_VIZ_PLUGIN to occnl-viz.so");
}

const Loaded& Plugin() {
    static std::mutex mutex;
    static Loaded loaded;
    const std::lock_guard<std::mutex> lock(mutex);
    if (loaded.table == nullptr) loaded = Load();  // a failure is retried at the next call
    return loaded;
}

const plugin::Table& Api() { return *Plugin().table; }

void Check(const std::string& error) {
    if (!error.empty()) throw Error(error);
}

}  // namespace

fs::path LoadVizPlugin() { return Plugin().path; }

void WriteLabelledPcd(const fs::path& path, const std::vector<fusion::FusedPoint>& points) {
    Check(Api().write_pcd(path, points));
}

std::vector<fusion::FusedPoint> ReadLabelledPcd(const fs::path& path) {
    std::vector<fusion::FusedPoint> points;
    Check(Api().read_pcd(path, &points));
    return points;
}

std::size_t WriteVoxelMesh(const std::vector<std::uint8_t>& labels, const GridSpec& grid,
                           const ClassTable& classes, const fs::path& path) {
    std::size_t faces = 0;
    Check(Api().write_mesh(labels, grid, classes, path, &faces));
    return faces;
}

void PlotClassDistribution(const std::vector<std::pair<std::string, pack::ClassCounts>>& series,
                           const ClassTable& classes, const fs::path& png,
                           const std::string& title) {
    Check(Api().plot_class_distribution(series, classes, png, title));
}

void RenderBirdsEye(const std::vector<std::uint8_t>& labels, const GridSpec& grid,
                    const ClassTable& classes, const fs::path& png, int scale) {
    Check(Api().render_birds_eye(labels, grid, classes, png, scale));
}

void PlotLines(const std::vector<LineSeries>& series, const std::string& x_label,
               const std::string& y_label, const std::string& title, const fs::path& png) {
    Check(Api().plot_lines(series, x_label, y_label, title, png));
}

void RenderCameraOverlay(const io::RgbImage& photo, const std::vector<std::uint8_t>& pixel_classes,
                         const ClassTable& classes, double alpha, const std::string& caption,
                         const fs::path& png) {
    Check(Api().render_camera(photo, pixel_classes, classes, alpha, caption, png));
}

void PlotGroupedBars(const std::vector<std::string>& groups, const std::vector<std::string>& series,
                     const std::vector<std::vector<double>>& values, const std::string& y_label,
                     const std::string& title, const fs::path& png) {
    Check(Api().plot_grouped_bars(groups, series, values, y_label, title, png));
}

void PlotHeatmap(const std::vector<std::string>& rows, const std::vector<std::string>& cols,
                 const std::vector<std::vector<double>>& counts, const std::string& row_label,
                 const std::string& col_label, const std::string& title, const fs::path& png) {
    Check(Api().plot_heatmap(rows, cols, counts, row_label, col_label, title, png));
}

}  // namespace occ::viz
