#include "occ/camera/Augment.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>

#include "occ/core/Error.hpp"
#include "occ/core/Random.hpp"

namespace occ::camera {

namespace {

constexpr double kPi = 3.14159265358979323846;

// BEVDet's get_rot(h): [[cos h, sin h], [-sin h, cos h]].
Eigen::Matrix2d Rot(double rad) {
    Eigen::Matrix2d r;
    r << std::cos(rad), std::sin(rad), -std::sin(rad), std::cos(rad);
    return r;
}

double Draw(std::uint64_t key, std::uint64_t what, double lo, double hi) {
    return lo + (hi - lo) * UnitDouble(CounterHash(key, 0xA06, what));
}

// For each output pixel (x, y): the input coordinates it samples, q = post_rot^-1 (p - post_tran).
template <typename Sample>
void ForEachSource(const ImageAug& aug, int width, int height, Sample&& sample) {
    const Eigen::Matrix2d inv = aug.post_rot.topLeftCorner<2, 2>().inverse();
    const Eigen::Vector2d t = aug.post_tran.head<2>();
    for (int y = 0; y < height; ++y) {
        for (int x = 0; x < width; ++x) {
            const Eigen::Vector2d q = inv * (Eigen::Vector2d(x, y) - t);
            sample(x, y, q.x(), q.y());
        }
    }
}

}  // namespace

Eigen::Vector2d ImageAug::Apply(const Eigen::Vector2d& q) const {
    return post_rot.topLeftCorner<2, 2>() * q + post_tran.head<2>();
}

void ComposeImageAug(ImageAug& a, int width, int height) {
    Eigen::Matrix2d rot = a.resize * Eigen::Matrix2d::Identity();
    Eigen::Vector2d tran(-a.crop_x, -a.crop_y);
    if (a.flip) {
        Eigen::Matrix2d f;
        f << -1, 0, 0, 1;
        rot = f * rot;
        tran = f * tran + Eigen::Vector2d(width, 0);
    }
    const Eigen::Matrix2d r = Rot(a.rotate_deg / 180.0 * kPi);
    const Eigen::Vector2d centre(width / 2.0, height / 2.0);
    rot = r * rot;
    tran = r * tran + (centre - r * centre);
    a.post_rot = Eigen::Matrix3d::Identity();
    a.post_rot.topLeftCorner<2, 2>() = rot;
    a.post_tran = Eigen::Vector3d(tran.x(), tran.y(), 0.0);
}

ImageAug SampleImageAug(const ImageAugConfig& c, int width_in, int height_in, bool train,
                        std::uint64_t key) {
    if (width_in <= 0 || height_in <= 0 || c.width <= 0 || c.height <= 0)
        Fail("image augmentation: sizes must be positive (input ", width_in, " x ", height_in,
             ", output ", c.width, " x ", c.height, ")");
    ImageAug a;
    a.resize = static_cast<double>(c.width) / width_in;
    if (train) a.resize += Draw(key, 0, c.resize_lo, c.resize_hi);
    a.resize_w = static_cast<int>(width_in * a.resize);
    a.resize_h = static_cast<int>(height_in * a.resize);
    const double crop_h =
        train ? Draw(key, 1, c.crop_h_lo, c.crop_h_hi) : 0.5 * (c.crop_h_lo + c.crop_h_hi);
    a.crop_y = static_cast<int>((1.0 - crop_h) * a.resize_h) - c.height;
    a.crop_x = train ? static_cast<int>(Draw(key, 2, 0.0, std::max(0, a.resize_w - c.width)))
                     : std::max(0, a.resize_w - c.width) / 2;
    a.flip = train && c.flip && UnitDouble(CounterHash(key, 0xA06, 3)) < 0.5;
    a.rotate_deg = train ? Draw(key, 4, -c.rotate_deg, c.rotate_deg) : 0.0;
    ComposeImageAug(a, c.width, c.height);
    return a;
}

io::RgbImage WarpImage(const io::RgbImage& in, const ImageAug& aug, int width, int height) {
    io::RgbImage out(width, height);
    ForEachSource(aug, width, height, [&](int x, int y, double qx, double qy) {
        const double fx = std::floor(qx);
        const double fy = std::floor(qy);
        if (fx < -1.0 || fy < -1.0 || fx >= in.width || fy >= in.height) return;
        const int x0 = static_cast<int>(fx);
        const int y0 = static_cast<int>(fy);
        const double ax = qx - fx;
        const double ay = qy - fy;
        double acc[3] = {0, 0, 0};
        for (int dy = 0; dy < 2; ++dy) {
            for (int dx = 0; dx < 2; ++dx) {
                const int sx = x0 + dx;
                const int sy = y0 + dy;
                if (sx < 0 || sy < 0 || sx >= in.width || sy >= in.height) continue;
                const double w = (dx ? ax : 1.0 - ax) * (dy ? ay : 1.0 - ay);
                const std::uint8_t* p = in.At(sx, sy);
                for (std::size_t ch = 0; ch < 3; ++ch) acc[ch] += w * p[ch];
            }
        }
        std::uint8_t* o = out.At(x, y);
        for (std::size_t ch = 0; ch < 3; ++ch)
            o[ch] = static_cast<std::uint8_t>(std::clamp(std::lround(acc[ch]), 0L, 255L));
    });
    return out;
}

std::vector<std::uint8_t> WarpLabels(const std::vector<std::uint8_t>& labels, int width_in,
                                     int height_in, const ImageAug& aug, int width, int height,
                                     std::uint8_t fill) {
    if (labels.size() != static_cast<std::size_t>(width_in) * static_cast<std::size_t>(height_in))
        Fail("label warp: ", labels.size(), " labels for ", width_in, " x ", height_in);
    std::vector<std::uint8_t> out(
        static_cast<std::size_t>(width) * static_cast<std::size_t>(height), fill);
    ForEachSource(aug, width, height, [&](int x, int y, double qx, double qy) {
        const long sx = std::lround(qx);
        const long sy = std::lround(qy);
        if (sx < 0 || sy < 0 || sx >= width_in || sy >= height_in) return;
        out[static_cast<std::size_t>(y) * static_cast<std::size_t>(width) +
            static_cast<std::size_t>(x)] =
            labels[static_cast<std::size_t>(sy) * static_cast<std::size_t>(width_in) +
                   static_cast<std::size_t>(sx)];
    });
    return out;
}

Eigen::Matrix4d BdaMatrix(const GridSpec& g, bool fx, bool fy, bool fz) {
    const Eigen::Vector3d c =
        g.origin.cast<double>() +
        0.5 * static_cast<double>(g.voxel_size) * Eigen::Vector3d(g.dims[0], g.dims[1], g.dims[2]);
    const Eigen::Vector3d s(fx ? -1.0 : 1.0, fy ? -1.0 : 1.0, fz ? -1.0 : 1.0);
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
    m.topLeftCorner<3, 3>() = s.asDiagonal();
    m.topRightCorner<3, 1>() = c - s.cwiseProduct(c);  // x' = s (x - c) + c
    return m;
}

BdaAug SampleBda(const GridSpec& grid, bool train, std::uint64_t key) {
    BdaAug b;
    if (train) {
        b.flip_x = UnitDouble(CounterHash(key, 0xBDA, 0)) < 0.5;
        b.flip_y = UnitDouble(CounterHash(key, 0xBDA, 1)) < 0.5;
        b.flip_z = UnitDouble(CounterHash(key, 0xBDA, 2)) < 0.5;
    }
    b.matrix = BdaMatrix(grid, b.flip_x, b.flip_y, b.flip_z);
    return b;
}

std::vector<std::uint8_t> FlipVoxels(const std::vector<std::uint8_t>& labels, const GridSpec& g,
                                     const BdaAug& bda) {
    if (static_cast<std::int64_t>(labels.size()) != g.NumVoxels())
        Fail("voxel flip: ", labels.size(), " labels for a grid of ", g.NumVoxels(), " voxels");
    if (!bda.flip_x && !bda.flip_y && !bda.flip_z) return labels;
    std::vector<std::uint8_t> out(labels.size());
    const int nx = g.dims[0], ny = g.dims[1], nz = g.dims[2];
    for (int i = 0; i < nx; ++i) {
        const int si = bda.flip_x ? nx - 1 - i : i;
        for (int j = 0; j < ny; ++j) {
            const int sj = bda.flip_y ? ny - 1 - j : j;
            for (int k = 0; k < nz; ++k) {
                const int sk = bda.flip_z ? nz - 1 - k : k;
                out[static_cast<std::size_t>(g.Linear(i, j, k))] =
                    labels[static_cast<std::size_t>(g.Linear(si, sj, sk))];
            }
        }
    }
    return out;
}

int DepthBins::Bins() const { return static_cast<int>(std::lround((d_max - d_min) / step)); }

std::vector<std::int16_t> DepthTargets(
    const Eigen::Matrix<float, Eigen::Dynamic, 4, Eigen::RowMajor>& points, const Pinhole& camera,
    const ImageAug& aug, int width, int height, const DepthBins& b) {
    if (b.patch <= 0 || width % b.patch != 0 || height % b.patch != 0)
        Fail("depth targets: the image (", width, " x ", height, ") must be a multiple of the ",
             b.patch, "-pixel patch");
    const int pw = width / b.patch;
    const int ph = height / b.patch;
    std::vector<double> nearest(static_cast<std::size_t>(pw) * static_cast<std::size_t>(ph),
                                INFINITY);
    for (Eigen::Index n = 0; n < points.rows(); ++n) {
        const Eigen::Vector3d p = points.row(n).head<3>().cast<double>();
        const auto proj = camera.Project(p);
        if (!proj) continue;
        const Eigen::Vector2d uv = aug.Apply(proj->uv);
        const double x = std::nearbyint(uv.x());
        const double y = std::nearbyint(uv.y());
        if (!(x >= 0 && x < width && y >= 0 && y < height)) continue;
        if (!(proj->depth >= b.d_min && proj->depth < b.d_max)) continue;
        const auto cell =
            static_cast<std::size_t>(static_cast<int>(y) / b.patch) * static_cast<std::size_t>(pw) +
            static_cast<std::size_t>(static_cast<int>(x) / b.patch);
        nearest[cell] = std::min(nearest[cell], proj->depth);
    }
    std::vector<std::int16_t> out(nearest.size(), -1);
    const int bins = b.Bins();
    for (std::size_t c = 0; c < nearest.size(); ++c) {
        if (!std::isfinite(nearest[c])) continue;
        const double v = (nearest[c] - (b.d_min - b.target_offset * b.step)) / b.step;
        if (v >= 0.0 && v < bins + 1) {
            const int bin = static_cast<int>(v) - 1;
            if (bin >= 0) out[c] = static_cast<std::int16_t>(bin);
        }
    }
    return out;
}

}  // namespace occ::camera
