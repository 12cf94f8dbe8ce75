#pragma once
// Culling for ray casts into the synthetic world, shared by the LiDAR and the camera.
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <vector>

#include "occ/synth/Geometry.hpp"

namespace occ::synth::detail {

constexpr double kTwoPi = 6.283185307179586;
constexpr int kBins = 720;  // 0.5 degree azimuth buckets

inline int BinOf(double azimuth) {
    double a = std::fmod(azimuth, kTwoPi);
    if (a < 0.0) a += kTwoPi;
    return std::min(kBins - 1, static_cast<int>(a / kTwoPi * kBins));
}

// For each azimuth bucket, the primitives whose footprint circle it overlaps, as seen from
// `origin`. A ray from the origin can only hit a primitive it passes over in xy, and its xy
// azimuth then lies in the primitive's interval, whatever its elevation.
struct AzimuthBins {
    std::vector<std::vector<int>> bins = std::vector<std::vector<int>>(kBins);

    AzimuthBins(const std::vector<Primitive>& prims, const Eigen::Vector3d& origin,
                double max_range) {
        const double bin_width = kTwoPi / kBins;
        for (int i = 0; i < static_cast<int>(prims.size()); ++i) {
            const Primitive& p = prims[static_cast<std::size_t>(i)];
            const double dx = p.center.x() - origin.x();
            const double dy = p.center.y() - origin.y();
            const double dist = std::hypot(dx, dy);
            const double r = p.FootprintRadius();
            if (dist - r > max_range) continue;
            if (dist <= r + 0.5) {
                for (auto& b : bins) b.push_back(i);
                continue;
            }
            const double centre = std::atan2(dy, dx);
            const double half = std::asin(std::min(1.0, r / dist)) + bin_width;
            const int n = static_cast<int>(std::ceil(2.0 * half / bin_width)) + 1;
            const int first = BinOf(centre - half);
            for (int k = 0; k < std::min(n, kBins); ++k)
                bins[static_cast<std::size_t>((first + k) % kBins)].push_back(i);
        }
    }
    const std::vector<int>& For(const Eigen::Vector3d& dir) const {
        return bins[static_cast<std::size_t>(BinOf(std::atan2(dir.y(), dir.x())))];
    }
};

// A uniform xy grid of square cells holding the primitives whose footprint square overlaps them,
// for rays that do not start at one origin (shadow rays).
struct CellGrid {
    double cell = 4.0;
    Eigen::Vector2d lo;
    int nx = 0, ny = 0;
    std::vector<std::vector<int>> cells;

    CellGrid(const std::vector<Primitive>& prims, const Eigen::Vector2d& centre, double reach,
             double cell_size = 4.0)
        : cell(cell_size), lo(centre - Eigen::Vector2d::Constant(reach)) {
        nx = ny = static_cast<int>(std::ceil(2.0 * reach / cell));
        cells.resize(static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny));
        for (int i = 0; i < static_cast<int>(prims.size()); ++i) {
            const Primitive& p = prims[static_cast<std::size_t>(i)];
            const double r = p.FootprintRadius();
            const int x0 =
                Clamp(static_cast<int>(std::floor((p.center.x() - r - lo.x()) / cell)), nx);
            const int x1 =
                Clamp(static_cast<int>(std::floor((p.center.x() + r - lo.x()) / cell)), nx);
            const int y0 =
                Clamp(static_cast<int>(std::floor((p.center.y() - r - lo.y()) / cell)), ny);
            const int y1 =
                Clamp(static_cast<int>(std::floor((p.center.y() + r - lo.y()) / cell)), ny);
            if (p.center.x() + r < lo.x() || p.center.y() + r < lo.y() ||
                p.center.x() - r > lo.x() + nx * cell || p.center.y() - r > lo.y() + ny * cell)
                continue;
            for (int x = x0; x <= x1; ++x) {
                for (int y = y0; y <= y1; ++y) cells[Index(x, y)].push_back(i);
            }
        }
    }
    static int Clamp(int v, int n) { return std::clamp(v, 0, n - 1); }
    std::size_t Index(int x, int y) const {
        return static_cast<std::size_t>(x) * static_cast<std::size_t>(ny) +
               static_cast<std::size_t>(y);
    }
    // The cells a segment from a (xy) of length `run` along unit-xy direction `d` passes, sampled
    // at a quarter cell; calls visit(cell primitives) once a cell.
    template <typename Visit>
    void Along(const Eigen::Vector2d& a, const Eigen::Vector2d& d, double run,
               Visit&& visit) const {
        long last = -1;
        const double stepl = 0.25 * cell;
        for (double s = 0.0; s <= run + stepl; s += stepl) {
            const Eigen::Vector2d q = a + s * d;
            const int x = static_cast<int>(std::floor((q.x() - lo.x()) / cell));
            const int y = static_cast<int>(std::floor((q.y() - lo.y()) / cell));
            if (x < 0 || y < 0 || x >= nx || y >= ny) continue;
            const auto idx = static_cast<long>(Index(x, y));
            if (idx == last) continue;
            last = idx;
            if (!visit(cells[static_cast<std::size_t>(idx)])) return;
        }
    }
};

}  // namespace occ::synth::detail
