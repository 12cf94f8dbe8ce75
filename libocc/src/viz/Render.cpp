// The only translation unit that includes OpenCV.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "occ/core/Error.hpp"
#include "occ/io/Files.hpp"
#include "viz/Backend.hpp"

namespace occ::viz::backend {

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
                if (l >= 1 && l < ClassTable::kNumTrain) {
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

namespace {

void Text(cv::Mat& img, const std::string& t, cv::Point at, double size = 0.42) {
    cv::putText(img, t, at, cv::FONT_HERSHEY_SIMPLEX, size, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
}

std::string Tick(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, v == std::floor(v) ? "%.0f" : "%.1f", v);
    return buf;
}

// A "nice" upper bound for an axis from 0 (1, 2 or 5 times a power of ten) and its step.
std::pair<double, double> NiceAxis(double hi) {
    if (!(hi > 0)) hi = 1;
    const double p = std::pow(10.0, std::floor(std::log10(hi)));
    for (const double m : {1.0, 2.0, 5.0, 10.0})
        if (hi <= m * p) return {m * p, m * p / 5};
    return {10 * p, 2 * p};
}

// Horizontal grid lines and their labels from 0 to y_max every y_step; py maps a value to a row.
template <typename Py>
void YGrid(cv::Mat& img, int left, int width, double y_max, double y_step, const Py& py) {
    const cv::Scalar grey(220, 220, 220);
    for (double y = 0; y <= y_max + 1e-9; y += y_step) {
        cv::line(img, {left, py(y)}, {left + width, py(y)}, grey, 1);
        Text(img, Tick(y), {left - 40, py(y) + 5});
    }
}

void Legend(cv::Mat& img, const std::vector<std::string>& names,
            const std::vector<cv::Scalar>& colours, int x, int y) {
    for (std::size_t s = 0; s < names.size(); ++s) {
        const int ly = y + static_cast<int>(s) * 18;
        cv::rectangle(img, {x, ly - 10}, {x + 12, ly + 2}, colours[s], cv::FILLED);
        Text(img, names[s], {x + 18, ly});
    }
}

}  // namespace

void RenderCameraOverlay(const io::RgbImage& photo, const std::vector<std::uint8_t>& pixels,
                         const ClassTable& classes, double alpha, const std::string& caption,
                         const std::filesystem::path& png) {
    const int w = photo.width;
    const int h = photo.height;
    if (pixels.size() != static_cast<std::size_t>(w) * static_cast<std::size_t>(h))
        Fail("render --camera: ", pixels.size(), " pixel classes for a ", w, " x ", h, " image");
    if (!(alpha >= 0.0 && alpha <= 1.0)) Fail("render --camera: alpha must be in [0, 1]");
    std::vector<long long> shown(ClassTable::kNumTrain, 0);
    const int strip = 26 + 20 * ((ClassTable::kNumTrain + 5) / 6);
    cv::Mat img(h + strip, std::max(w, 640), CV_8UC3, cv::Scalar(255, 255, 255));
    for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
            const std::uint8_t* p = photo.At(x, y);
            const std::uint8_t l =
                pixels[static_cast<std::size_t>(y) * static_cast<std::size_t>(w) +
                       static_cast<std::size_t>(x)];
            std::array<double, 3> rgb = {double(p[0]), double(p[1]), double(p[2])};
            if (l >= 1 && l < ClassTable::kNumTrain) {
                ++shown[l];
                const Rgb c = classes.TrainRgb(l);
                for (std::size_t ch = 0; ch < 3; ++ch)
                    rgb[ch] = alpha * c[ch] + (1.0 - alpha) * rgb[ch];
            }
            img.at<cv::Vec3b>(y, x) = cv::Vec3b(static_cast<std::uint8_t>(std::lround(rgb[2])),
                                                static_cast<std::uint8_t>(std::lround(rgb[1])),
                                                static_cast<std::uint8_t>(std::lround(rgb[0])));
        }
    }
    Text(img, caption, {6, h + 18}, 0.45);
    int slot = 0;
    for (int c = 1; c < ClassTable::kNumTrain; ++c) {
        if (shown[static_cast<std::size_t>(c)] == 0) continue;
        const int x = 6 + (slot % 6) * 105;
        const int y = h + 28 + (slot / 6) * 20;
        cv::rectangle(img, {x, y}, {x + 12, y + 12},
                      Bgr(classes.TrainRgb(static_cast<std::uint8_t>(c))), cv::FILLED);
        Text(img, classes.TrainName(static_cast<std::uint8_t>(c)), {x + 16, y + 11}, 0.38);
        ++slot;
    }
    WritePng(png, img);
}

void PlotLines(const std::vector<LineSeries>& series, const std::string& x_label,
               const std::string& y_label, const std::string& title,
               const std::filesystem::path& png) {
    if (series.empty()) Fail(png.string(), ": line plot without series");
    const int left = 70, right = 230, top = 50, bottom = 60, width = 900, height = 520;
    cv::Mat img(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
    double x_lo = INFINITY, x_hi = -INFINITY, y_hi = 0;
    for (const LineSeries& s : series) {
        for (std::size_t i = 0; i < s.x.size(); ++i) {
            if (!std::isfinite(s.y[i])) continue;
            x_lo = std::min(x_lo, s.x[i]);
            x_hi = std::max(x_hi, s.x[i]);
            y_hi = std::max(y_hi, s.y[i]);
        }
    }
    if (!(x_hi > x_lo)) {
        x_lo -= 1;
        x_hi += 1;
    }
    const auto [y_max, y_step] = NiceAxis(y_hi);
    const int pw = width - left - right, ph = height - top - bottom;
    const auto px = [&](double x) {
        return left + static_cast<int>(std::lround((x - x_lo) / (x_hi - x_lo) * pw));
    };
    const auto py = [&, y_max = y_max](double y) {
        return top + ph - static_cast<int>(std::lround(y / y_max * ph));
    };
    const cv::Scalar black(0, 0, 0);
    YGrid(img, left, pw, y_max, y_step, py);
    std::vector<double> xs;
    for (const LineSeries& s : series)
        for (const double x : s.x) xs.push_back(x);
    std::sort(xs.begin(), xs.end());
    xs.erase(std::unique(xs.begin(), xs.end()), xs.end());
    for (const double x : xs) {
        cv::line(img, {px(x), top + ph}, {px(x), top + ph + 5}, black, 1);
        Text(img, Tick(x), {px(x) - 8, top + ph + 22});
    }
    cv::line(img, {left, top}, {left, top + ph}, black, 1);
    cv::line(img, {left, top + ph}, {left + pw, top + ph}, black, 1);
    std::vector<std::string> names;
    std::vector<cv::Scalar> colours;
    int shared = 0;
    for (const LineSeries& s : series) shared = std::max(shared, s.colour + 1);
    for (std::size_t s = 0; s < series.size(); ++s) {
        const cv::Scalar colour = series[s].colour >= 0
                                      ? SeriesColour(static_cast<std::size_t>(series[s].colour),
                                                     static_cast<std::size_t>(shared))
                                      : SeriesColour(s, series.size());
        names.push_back(series[s].name);
        colours.push_back(colour);
        cv::Point prev(-1, -1);
        for (std::size_t i = 0; i < series[s].x.size(); ++i) {
            if (!std::isfinite(series[s].y[i])) continue;
            const cv::Point p(px(series[s].x[i]), py(series[s].y[i]));
            if (prev.x >= 0) {
                if (series[s].dashed) {
                    for (int k = 0; k < 10; k += 2) {
                        const cv::Point a = prev + (p - prev) * k / 10;
                        const cv::Point b = prev + (p - prev) * (k + 1) / 10;
                        cv::line(img, a, b, colour, 2, cv::LINE_AA);
                    }
                } else {
                    cv::line(img, prev, p, colour, 2, cv::LINE_AA);
                }
            }
            cv::circle(img, p, 4, colour, cv::FILLED, cv::LINE_AA);
            prev = p;
        }
    }
    Legend(img, names, colours, left + pw + 20, top + 10);
    Text(img, title, {left, 26}, 0.6);
    Text(img, y_label, {left, top - 8});
    Text(img, x_label, {left + pw / 2 - 40, height - 16});
    WritePng(png, img);
}

void PlotGroupedBars(const std::vector<std::string>& groups, const std::vector<std::string>& series,
                     const std::vector<std::vector<double>>& values, const std::string& y_label,
                     const std::string& title, const std::filesystem::path& png) {
    if (groups.empty() || series.empty() || values.size() != series.size())
        Fail(png.string(), ": bar plot without data");
    const int left = 70, right = 200, top = 50, bottom = 130;
    const int group_w = std::max(30, 6 * static_cast<int>(series.size()) + 10);
    const int width = left + right + group_w * static_cast<int>(groups.size());
    const int height = 520;
    cv::Mat img(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
    double hi = 0;
    for (const auto& v : values)
        for (const double x : v)
            if (std::isfinite(x)) hi = std::max(hi, x);
    const auto [y_max, y_step] = NiceAxis(hi);
    const int pw = group_w * static_cast<int>(groups.size()), ph = height - top - bottom;
    const auto py = [&, y_max = y_max](double y) {
        return top + ph - static_cast<int>(std::lround(y / y_max * ph));
    };
    const cv::Scalar black(0, 0, 0);
    YGrid(img, left, pw, y_max, y_step, py);
    const int bar = std::max(2, (group_w - 8) / static_cast<int>(series.size()));
    for (std::size_t g = 0; g < groups.size(); ++g) {
        const int x0 = left + static_cast<int>(g) * group_w + 4;
        for (std::size_t s = 0; s < series.size(); ++s) {
            const double v = g < values[s].size() ? values[s][g] : NAN;
            if (!std::isfinite(v) || v <= 0) continue;
            const int x = x0 + static_cast<int>(s) * bar;
            cv::rectangle(img, {x, py(v)}, {x + bar - 1, top + ph - 1},
                          SeriesColour(s, series.size()), cv::FILLED);
        }
        cv::Mat text(18, bottom - 10, CV_8UC3, cv::Scalar(255, 255, 255));
        Text(text, groups[g], {2, 13}, 0.4);
        cv::Mat rotated;
        cv::rotate(text, rotated, cv::ROTATE_90_COUNTERCLOCKWISE);
        const int rx = std::clamp(x0 + group_w / 2 - 12, 0, width - rotated.cols);
        rotated.copyTo(img(cv::Rect(rx, top + ph + 6, rotated.cols, rotated.rows)));
    }
    cv::line(img, {left, top}, {left, top + ph}, black, 1);
    cv::line(img, {left, top + ph}, {left + pw, top + ph}, black, 1);
    std::vector<cv::Scalar> colours;
    for (std::size_t s = 0; s < series.size(); ++s)
        colours.push_back(SeriesColour(s, series.size()));
    Legend(img, series, colours, left + pw + 20, top + 10);
    Text(img, title, {left, 26}, 0.6);
    Text(img, y_label, {left, top - 8});
    WritePng(png, img);
}

void PlotHeatmap(const std::vector<std::string>& rows, const std::vector<std::string>& cols,
                 const std::vector<std::vector<double>>& counts, const std::string& row_label,
                 const std::string& col_label, const std::string& title,
                 const std::filesystem::path& png) {
    if (rows.empty() || cols.empty() || counts.size() != rows.size())
        Fail(png.string(), ": heat map without data");
    for (const auto& r : counts)
        if (r.size() != cols.size()) Fail(png.string(), ": heat map rows of unequal length");
    const int cell = 26, left = 140, top = 60, bottom = 130, bar_w = 18, right = 110;
    const int nr = static_cast<int>(rows.size()), nc = static_cast<int>(cols.size());
    const int width = left + nc * cell + 30 + bar_w + right, height = top + nr * cell + bottom;
    cv::Mat img(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
    double hi = 1;
    for (const auto& r : counts)
        for (const double v : r)
            if (std::isfinite(v)) hi = std::max(hi, v);
    const int decades = std::max(1, static_cast<int>(std::ceil(std::log10(hi))));
    // 1 .. 10^decades -> 0 .. 255 of OpenCV's viridis map.
    const auto colour = [&](double v) {
        const double t = std::clamp(std::log10(std::max(v, 1.0)) / decades, 0.0, 1.0);
        cv::Mat grey(1, 1, CV_8UC1, cv::Scalar(std::round(t * 255))), bgr;
        cv::applyColorMap(grey, bgr, cv::COLORMAP_VIRIDIS);
        const cv::Vec3b c = bgr.at<cv::Vec3b>(0, 0);
        return cv::Scalar(c[0], c[1], c[2]);
    };
    const cv::Scalar black(0, 0, 0), grey(210, 210, 210);
    for (int r = 0; r < nr; ++r) {
        for (int c = 0; c < nc; ++c) {
            const double v = counts[static_cast<std::size_t>(r)][static_cast<std::size_t>(c)];
            const cv::Point a(left + c * cell, top + r * cell), b(a.x + cell - 1, a.y + cell - 1);
            if (std::isfinite(v) && v > 0) cv::rectangle(img, a, b, colour(v), cv::FILLED);
            cv::rectangle(img, a, b, grey, 1);
        }
        Text(img, rows[static_cast<std::size_t>(r)], {8, top + r * cell + cell / 2 + 5}, 0.42);
    }
    for (int c = 0; c < nc; ++c) {
        cv::Mat text(18, bottom - 30, CV_8UC3, cv::Scalar(255, 255, 255));
        Text(text, cols[static_cast<std::size_t>(c)], {2, 13}, 0.42);
        cv::Mat rotated;
        cv::rotate(text, rotated, cv::ROTATE_90_COUNTERCLOCKWISE);
        rotated.copyTo(img(cv::Rect(left + c * cell + cell / 2 - 9, top + nr * cell + 6,
                                    rotated.cols, rotated.rows)));
    }
    cv::rectangle(img, {left, top}, {left + nc * cell - 1, top + nr * cell - 1}, black, 1);
    // The colour bar, one tick per decade.
    const int bx = left + nc * cell + 30, bh = nr * cell;
    for (int y = 0; y < bh; ++y) {
        const double v = std::pow(10.0, decades * (1.0 - static_cast<double>(y) / (bh - 1)));
        cv::line(img, {bx, top + y}, {bx + bar_w, top + y}, colour(v), 1);
    }
    cv::rectangle(img, {bx, top}, {bx + bar_w, top + bh - 1}, black, 1);
    for (int d = 0; d <= decades; ++d) {
        const int y = top + bh - 1 - static_cast<int>(std::lround(double(d) / decades * (bh - 1)));
        cv::line(img, {bx + bar_w, y}, {bx + bar_w + 4, y}, black, 1);
        Text(img, d == 0 ? "1" : "1e" + std::to_string(d), {bx + bar_w + 7, y + 5}, 0.42);
    }
    Text(img, "voxels (log)", {bx - 10, top - 10}, 0.42);
    Text(img, title, {8, 24}, 0.55);
    Text(img, row_label + " (rows) -> " + col_label + " (columns)", {8, 46}, 0.45);
    WritePng(png, img);
}

}  // namespace occ::viz::backend
