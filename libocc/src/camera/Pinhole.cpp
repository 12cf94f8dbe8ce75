#include "occ/camera/Pinhole.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>

#include "occ/core/Error.hpp"

namespace occ::camera {

Pinhole::Pinhole(const Matrix34f& p2, const Eigen::Matrix4f& tr, int width, int height)
    : Pinhole(Eigen::Matrix<double, 3, 4>(p2.cast<double>()), Eigen::Matrix4d(tr.cast<double>()),
              width, height) {}

Pinhole::Pinhole(const Eigen::Matrix<double, 3, 4>& p2, const Eigen::Matrix4d& tr, int width,
                 int height)
    : p2_(p2), tr_(tr), width_(width), height_(height) {
    if (width <= 0 || height <= 0) Fail("camera: image size ", width, " x ", height);
    velo_to_image_ = p2_ * tr_;
    const Eigen::Matrix3d m = velo_to_image_.leftCols<3>();
    if (!std::isfinite(m.determinant()) || std::abs(m.determinant()) < 1e-9)
        Fail("camera: P2 * Tr is singular (P2 has no focal length?)");
    inv_m_ = m.inverse();
    centre_velo_ = -inv_m_ * velo_to_image_.col(3);
}

std::optional<Projection> Pinhole::Project(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d h = velo_to_image_.leftCols<3>() * p + velo_to_image_.col(3);
    if (!(h.z() > 1e-6)) return std::nullopt;
    return Projection{{h.x() / h.z(), h.y() / h.z()}, h.z()};
}

Eigen::Vector3d Pinhole::RayVelo(double u, double v) const {
    return (inv_m_ * Eigen::Vector3d(u, v, 1.0)).normalized();
}

namespace {

// Entry and exit distances of the ray o + t d through the box [lo, hi] (slab method).
bool ClipToBox(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& lo,
               const Eigen::Vector3d& hi, double* t0, double* t1) {
    double enter = 0.0;
    double leave = std::numeric_limits<double>::infinity();
    for (Eigen::Index a = 0; a < 3; ++a) {
        if (std::abs(d[a]) < 1e-15) {
            if (o[a] < lo[a] || o[a] > hi[a]) return false;
            continue;
        }
        double ta = (lo[a] - o[a]) / d[a];
        double tb = (hi[a] - o[a]) / d[a];
        if (ta > tb) std::swap(ta, tb);
        enter = std::max(enter, ta);
        leave = std::min(leave, tb);
    }
    *t0 = enter;
    *t1 = leave;
    return enter < leave;
}

std::uint8_t FirstClass(const std::vector<std::uint8_t>& ids, const GridSpec& g,
                        const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
    const Eigen::Vector3d lo = g.origin.cast<double>();
    const double s = g.voxel_size;
    const Eigen::Vector3d hi = lo + s * Eigen::Vector3d(g.dims[0], g.dims[1], g.dims[2]);
    double t0 = 0.0;
    double t1 = 0.0;
    if (!ClipToBox(o, d, lo, hi, &t0, &t1)) return 255;
    const Eigen::Vector3d entry = o + (t0 + 1e-9) * d;
    int v[3];
    int step[3];
    double next[3];
    double delta[3];
    for (std::size_t a = 0; a < 3; ++a) {
        const auto e = static_cast<Eigen::Index>(a);
        const double da = d[e];
        v[a] = std::clamp(static_cast<int>(std::floor((entry[e] - lo[e]) / s)), 0, g.dims[a] - 1);
        step[a] = da > 0 ? 1 : -1;
        const double boundary = lo[e] + (v[a] + (da > 0 ? 1 : 0)) * s;
        next[a] =
            std::abs(da) < 1e-15 ? std::numeric_limits<double>::infinity() : (boundary - o[e]) / da;
        delta[a] =
            std::abs(da) < 1e-15 ? std::numeric_limits<double>::infinity() : s / std::abs(da);
    }
    for (;;) {
        const std::uint8_t id = ids[static_cast<std::size_t>(g.Linear(v[0], v[1], v[2]))];
        if (id != 0 && id != 255) return id;
        const std::size_t a =
            next[0] < next[1] ? (next[0] < next[2] ? 0u : 2u) : (next[1] < next[2] ? 1u : 2u);
        v[a] += step[a];
        if (v[a] < 0 || v[a] >= g.dims[a] || next[a] > t1) return 255;
        next[a] += delta[a];
    }
}

}  // namespace

std::vector<std::uint8_t> VisibleVoxelClasses(const std::vector<std::uint8_t>& train_ids,
                                              const GridSpec& grid, const Pinhole& camera) {
    if (static_cast<std::int64_t>(train_ids.size()) != grid.NumVoxels())
        Fail("camera: ", train_ids.size(), " labels for a grid of ", grid.NumVoxels(), " voxels");
    std::vector<std::uint8_t> out(
        static_cast<std::size_t>(camera.Width()) * static_cast<std::size_t>(camera.Height()), 255);
    const Eigen::Vector3d o = camera.CentreVelo();
    for (int y = 0; y < camera.Height(); ++y) {
        for (int x = 0; x < camera.Width(); ++x) {
            out[static_cast<std::size_t>(y) * static_cast<std::size_t>(camera.Width()) +
                static_cast<std::size_t>(x)] = FirstClass(train_ids, grid, o, camera.RayVelo(x, y));
        }
    }
    return out;
}

}  // namespace occ::camera
