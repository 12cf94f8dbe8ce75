// The only translation unit that includes OpenCV.
#include "occ/viz/Render.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "occ/core/Error.hpp"
#include "occ/io/Files.hpp"

namespace occ::viz {

namespace {

cv::Scalar Bgr(const Rgb& c) { return cv::Scalar(c[2], c[1], c[0]); }

void WritePng(const std::filesystem::path& png, const cv::Mat& image) {
    std::vector<std::uint8_t> bytes;
    if (!cv::imencode(".png", image, bytes)) Fail(png.string(), ": PNG encoding failed");
    io::WriteAtomic(png, bytes);
}

// A distinct colour per series (not class colours, which label the axis).
cv::Scalar SeriesColour(std::size_t s, std::size_t n) {
    cv::Mat hsv(1, 1, CV_8UC3,
                cv::Scalar(static_cast<double>(170 * s / std::max<std::size_t>(1, n)), 200, 220));
    cv::Mat bgr;
    cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
    const cv::Vec3b c = bgr.at<cv::Vec3b>(0, 0);
    return cv::Scalar(c[0], c[1], c[2]);
}

}  // namespace

void PlotClassDistribution(const std::vector<std::pair<std::string, pack::ClassCounts>>& series,
                           const ClassTable& classes, const std::filesystem::path& png,
                           const std::string& title) {
    if (series.empty()) Fail("class distribution plot: no series");
    const int classes_n = ClassTable::kNumTrain;
    const int left = 90, right = 30, top = 60, bottom = 150;
    const int group = std::max(40, 10 * static_cast<int>(series.size()) + 12);
    const int width = left + right + group * classes_n;
    const int height = 560;
    cv::Mat img(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
    // Frequencies: fraction of the evaluated voxels (255 excluded).
    double lo = 1.0;
    std::vector<std::vector<double>> freq;
    for (const auto& [name, counts] : series) {
        double total = 0;
        for (int c = 0; c < classes_n; ++c)
            total += static_cast<double>(counts[static_cast<std::size_t>(c)]);
        std::vector<double> f(classes_n, 0.0);
        for (int c = 0; c < classes_n; ++c) {
            f[static_cast<std::size_t>(c)] =
                total > 0 ? static_cast<double>(counts[static_cast<std::size_t>(c)]) / total : 0.0;
            if (f[static_cast<std::size_t>(c)] > 0)
                lo = std::min(lo, f[static_cast<std::size_t>(c)]);
        }
        freq.push_back(f);
    }
    const int decades = std::max(1, static_cast<int>(std::ceil(-std::log10(lo))));
    const int plot_h = height - top - bottom;
    const auto y_of = [&](double f) {
        if (f <= 0) return top + plot_h;
        const double t = (std::log10(f) + decades) / decades;  // 10^-decades .. 1 -> 0 .. 1
        return top + plot_h - static_cast<int>(std::lround(std::clamp(t, 0.0, 1.0) * plot_h));
    };
    const cv::Scalar black(0, 0, 0), grey(200, 200, 200);
    for (int d = 0; d <= decades; ++d) {
        const int y = y_of(std::pow(10.0, -d));
        cv::line(img, {left, y}, {width - right, y}, grey, 1);
        cv::putText(img, "1e-" + std::to_string(d), {8, y + 5}, cv::FONT_HERSHEY_SIMPLEX, 0.45,
                    black, 1, cv::LINE_AA);
    }
    cv::line(img, {left, top}, {left, top + plot_h}, black, 1);
    cv::line(img, {left, top + plot_h}, {width - right, top + plot_h}, black, 1);
    const int bar = std::max(3, (group - 12) / static_cast<int>(series.size()));
    for (int c = 0; c < classes_n; ++c) {
        const int x0 = left + c * group + 6;
        for (std::size_t s = 0; s < series.size(); ++s) {
            const int x = x0 + static_cast<int>(s) * bar;
            const int y = y_of(freq[s][static_cast<std::size_t>(c)]);
            if (y < top + plot_h)
                cv::rectangle(img, {x, y}, {x + bar - 1, top + plot_h - 1},
                              SeriesColour(s, series.size()), cv::FILLED);
        }
        // Class name, rotated, under a swatch of the class colour.
        const int cx = left + c * group + group / 2;
        cv::rectangle(img, {cx - 6, top + plot_h + 6}, {cx + 6, top + plot_h + 16},
                      Bgr(classes.TrainRgb(c)), cv::FILLED);
        cv::Mat text(20, bottom - 24, CV_8UC3, cv::Scalar(255, 255, 255));
        cv::putText(text, classes.TrainName(c), {2, 14}, cv::FONT_HERSHEY_SIMPLEX, 0.42, black, 1,
                    cv::LINE_AA);
        cv::Mat rotated;
        cv::rotate(text, rotated, cv::ROTATE_90_COUNTERCLOCKWISE);
        const int rx = std::clamp(cx - 10, 0, width - rotated.cols);
        rotated.copyTo(img(cv::Rect(rx, top + plot_h + 20, rotated.cols,
                                    std::min(rotated.rows, height - top - plot_h - 20))));
    }
    cv::putText(img, title, {left, 24}, cv::FONT_HERSHEY_SIMPLEX, 0.6, black, 1, cv::LINE_AA);
    cv::putText(img, "voxel frequency (log scale, fraction of evaluated voxels)", {left, 46},
                cv::FONT_HERSHEY_SIMPLEX, 0.42, black, 1, cv::LINE_AA);
    int lx = width - right - 10;
    for (std::size_t s = series.size(); s-- > 0;) {
        const int w = static_cast<int>(series[s].first.size()) * 8 + 26;
        lx -= w;
        cv::rectangle(img, {lx, 36}, {lx + 12, 48}, SeriesColour(s, series.size()), cv::FILLED);
        cv::putText(img, series[s].first, {lx + 16, 47}, cv::FONT_HERSHEY_SIMPLEX, 0.42, black, 1,
                    cv::LINE_AA);
    }
    WritePng(png, img);
}

void RenderBirdsEye(const std::vector<std::uint8_t>& labels, const GridSpec& grid,
                    const ClassTable& classes, const std::filesystem::path& png, int scale) {
    if (labels.size() != static_cast<std::size_t>(grid.NumVoxels()))
        Fail("render: labels do not fit the grid ", grid.Describe());
    const int nx = grid.dims[0], ny = grid.dims[1], nz = grid.dims[2];
    cv::Mat img(nx, ny, CV_8UC3, cv::Scalar(0, 0, 0));
    for (int i = 0; i < nx; ++i) {
        for (int j = 0; j < ny; ++j) {
            cv::Vec3b colour(0, 0, 0);
            for (int k = nz - 1; k >= 0; --k) {
                const std::uint8_t l = labels[static_cast<std::size_t>(grid.Linear(i, j, k))];
                if (l >= 1 && l < 20) {
                    const Rgb c = classes.TrainRgb(l);
                    colour = cv::Vec3b(c[2], c[1], c[0]);
                    break;
                }
                if (l == 0) colour = cv::Vec3b(48, 48, 48);
            }
            img.at<cv::Vec3b>(nx - 1 - i, ny - 1 - j) = colour;  // x up, y left
        }
    }
    cv::Mat big;
    cv::resize(img, big, {ny * scale, nx * scale}, 0, 0, cv::INTER_NEAREST);
    WritePng(png, big);
}

}  // namespace occ::viz
