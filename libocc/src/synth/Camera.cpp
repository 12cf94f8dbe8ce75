#include "occ/synth/Camera.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "occ/core/Random.hpp"
#include "occ/io/PointCloudIo.hpp"
#include "synth/Culling.hpp"

namespace occ::synth {

namespace {

using Colour = std::array<double, 3>;

// Built-in base colours (sRGB) per raw id, chosen to look like a sunny KITTI street.
const std::vector<std::pair<std::uint16_t, Colour>>& DefaultAlbedo() {
    static const std::vector<std::pair<std::uint16_t, Colour>> table = {
        {1, {120, 120, 120}},  {10, {150, 40, 40}},   {11, {40, 40, 45}},    {13, {215, 190, 40}},
        {15, {60, 60, 70}},    {16, {150, 150, 160}}, {18, {200, 200, 205}}, {20, {120, 120, 130}},
        {30, {70, 60, 110}},   {31, {60, 90, 140}},   {32, {80, 70, 60}},    {40, {82, 82, 86}},
        {44, {105, 103, 100}}, {48, {160, 156, 148}}, {49, {125, 115, 100}}, {50, {190, 170, 140}},
        {51, {125, 100, 75}},  {52, {140, 140, 130}}, {60, {225, 225, 215}}, {70, {55, 105, 40}},
        {71, {95, 70, 45}},    {72, {120, 130, 65}},  {80, {130, 132, 138}}, {81, {30, 80, 190}},
        {99, {70, 85, 70}}};
    return table;
}

// Moving ids are drawn as their static class.
std::uint16_t StaticOf(std::uint16_t raw) {
    switch (raw) {
        case 252:
            return 10;
        case 253:
            return 31;
        case 254:
            return 30;
        case 255:
            return 32;
        case 256:
            return 16;
        case 257:
            return 13;
        case 258:
            return 18;
        case 259:
            return 20;
        default:
            return raw;
    }
}

bool IsVehicle(std::uint16_t raw) {
    const std::uint16_t s = StaticOf(raw);
    return s == 10 || s == 13 || s == 15 || s == 16 || s == 18 || s == 20 || s == 11;
}

double Unit(std::uint64_t seed, std::uint64_t a, std::uint64_t b, std::uint64_t c = 0) {
    return UnitDouble(CounterHash(seed, a, b, c));
}

// Car paints and clothes: an instance picks one and a brightness.
const Colour kPaints[] = {{150, 30, 30},   {30, 50, 120}, {215, 215, 215}, {25, 25, 28},
                          {160, 162, 168}, {90, 95, 100}, {40, 90, 60},    {190, 150, 40},
                          {110, 20, 40},   {70, 110, 160}};
const Colour kClothes[] = {{40, 40, 60}, {140, 30, 30},  {200, 200, 190}, {60, 80, 50},
                           {30, 30, 30}, {150, 120, 80}, {50, 90, 150}};
const Colour kFacades[] = {{190, 170, 140}, {160, 80, 60},   {200, 195, 185},
                           {130, 125, 120}, {175, 150, 110}, {220, 210, 180}};

// Trilinear value noise in [0, 1) on a lattice of unit spacing (x in lattice units).
double ValueNoise(std::uint64_t seed, const Eigen::Vector3d& x) {
    const Eigen::Vector3d f = x.array().floor();
    const Eigen::Vector3d a = x - f;
    const auto ix = static_cast<std::int64_t>(f.x());
    const auto iy = static_cast<std::int64_t>(f.y());
    const auto iz = static_cast<std::int64_t>(f.z());
    double acc = 0.0;
    for (int c = 0; c < 8; ++c) {
        const int dx = c & 1, dy = (c >> 1) & 1, dz = (c >> 2) & 1;
        const double w =
            (dx ? a.x() : 1 - a.x()) * (dy ? a.y() : 1 - a.y()) * (dz ? a.z() : 1 - a.z());
        acc += w * Unit(seed, static_cast<std::uint64_t>(ix + dx),
                        static_cast<std::uint64_t>(iy + dy), static_cast<std::uint64_t>(iz + dz));
    }
    return acc;
}

// What a ray hit: its distance, labels, the primitive (-1 for the ground) and the normal.
struct Hit {
    double t = std::numeric_limits<double>::infinity();
    std::uint16_t semantic = 0;
    std::uint16_t instance = 0;
    int primitive = -1;
};

}  // namespace

CameraRenderer::CameraRenderer(const SynthConfig& config, const Street& street)
    : camera_(config.camera), street_(&street), albedo_(65536, Colour{128, 128, 128}) {
    for (const auto& [raw, c] : DefaultAlbedo()) albedo_[raw] = c;
    for (const auto& [raw, c] : camera_.albedo)
        albedo_[raw] = {double(c[0]), double(c[1]), double(c[2])};
    const double az = camera_.sun_azimuth_deg * M_PI / 180.0;
    const double el = camera_.sun_elevation_deg * M_PI / 180.0;
    sun_ = Eigen::Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
}

std::array<double, 3> CameraRenderer::Albedo(std::uint16_t raw) const {
    return albedo_[StaticOf(raw)];
}

namespace {

// The colour of a surface point before lighting.
Colour SurfaceColour(const Colour& base, std::uint16_t semantic, std::uint16_t instance,
                     const Primitive* prim, const Eigen::Vector3d& x, std::uint64_t seed,
                     double texture) {
    Colour c = base;
    const std::uint16_t s = StaticOf(semantic);
    if (instance > 0) {
        const std::uint64_t pick = CounterHash(seed, 0xC0105, instance);
        if (IsVehicle(semantic) && s != 13) {
            c = kPaints[pick % (sizeof kPaints / sizeof kPaints[0])];
        } else if (s == 30 || s == 31 || s == 32) {
            c = kClothes[pick % (sizeof kClothes / sizeof kClothes[0])];
        }
        const double k = 0.85 + 0.3 * UnitDouble(CounterHash(seed, 0xB41, instance));
        for (double& v : c) v *= k;
    } else if (prim != nullptr && (s == 50 || s == 70 || s == 51)) {
        // Stuff varies per primitive: facades by palette, vegetation and fences by tone.
        const auto key =
            static_cast<std::uint64_t>(std::llround(prim->center.x() * 10.0)) * 1000003u +
            static_cast<std::uint64_t>(std::llround(prim->center.y() * 10.0));
        const std::uint64_t pick = CounterHash(seed, 0xFACADE, key);
        if (s == 50) c = kFacades[pick % (sizeof kFacades / sizeof kFacades[0])];
        const double k = 0.85 + 0.3 * UnitDouble(CounterHash(seed, 0x70, key));
        for (double& v : c) v *= k;
    }
    // Texture fixed to the surface: two octaves of value noise, weaker on painted vehicles.
    const double amp = texture * (IsVehicle(semantic) ? 0.35 : 1.0);
    if (amp > 0.0) {
        const double n =
            0.6 * ValueNoise(seed ^ 0x7E47, x * 2.0) + 0.4 * ValueNoise(seed ^ 0x7E48, x * 9.0);
        const double m = 1.0 + amp * 2.0 * (n - 0.5);
        for (double& v : c) v *= m;
    }
    return c;
}

}  // namespace

CameraFrame CameraRenderer::Render(const std::vector<Primitive>& prims,
                                   const Eigen::Isometry3d& sensor_to_world,
                                   const camera::Pinhole& pinhole, std::uint64_t seed) const {
    const int w = pinhole.Width();
    const int h = pinhole.Height();
    CameraFrame out;
    out.image = io::RgbImage(w, h);
    const auto n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
    out.labels.assign(n, 0);
    out.depth.assign(n, std::numeric_limits<float>::infinity());
    const Eigen::Vector3d origin = sensor_to_world * pinhole.CentreVelo();
    const Eigen::Matrix3d rot = sensor_to_world.linear();
    // The optical axis in the world frame, for depths: the direction of the principal point.
    const Eigen::Matrix3d m = pinhole.VeloToImage().leftCols<3>();
    const Eigen::Vector3d axis = (rot * m.row(2).transpose()).normalized();
    const detail::AzimuthBins bins(prims, origin, camera_.max_range);
    const detail::CellGrid shadow_grid(prims, origin.head<2>(), camera_.max_range + 30.0);
    double top = 0.0;
    for (const Primitive& p : prims) top = std::max(top, p.center.z() + p.half.z());
    std::vector<std::uint32_t> stamp(prims.size(), 0);
    std::uint32_t ray_id = 0;
    const Eigen::Vector2d sun_xy = sun_.head<2>().normalized();
    const double sun_run_per_metre = std::hypot(sun_.x(), sun_.y()) / sun_.z();
    const Colour horizon{205, 214, 226};
    const Colour zenith{92, 138, 204};
    for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
            const std::size_t px = static_cast<std::size_t>(y) * static_cast<std::size_t>(w) +
                                   static_cast<std::size_t>(x);
            const Ray ray{origin, rot * pinhole.RayVelo(x, y)};
            Hit hit;
            if (ray.dir.z() < -1e-9) {
                const double t = -origin.z() / ray.dir.z();
                if (t > 0.0 && t < camera_.max_range) {
                    hit.t = t;
                    hit.semantic = street_->GroundLabel((origin + t * ray.dir).head<2>());
                }
            }
            for (const int i : bins.For(ray.dir)) {
                const Primitive& p = prims[static_cast<std::size_t>(i)];
                if (const auto t = Intersect(p, ray, 0.0, std::min(hit.t, camera_.max_range))) {
                    hit.t = *t;
                    hit.semantic = p.semantic;
                    hit.instance = p.instance;
                    hit.primitive = i;
                }
            }
            const double up = std::max(0.0, ray.dir.z());
            const double g = std::sqrt(std::min(1.0, up * 3.0));
            Colour sky;
            for (std::size_t c = 0; c < 3; ++c) sky[c] = horizon[c] + g * (zenith[c] - horizon[c]);
            Colour colour = sky;
            if (std::isfinite(hit.t)) {
                const Eigen::Vector3d xw = origin + hit.t * ray.dir;
                const Primitive* prim =
                    hit.primitive >= 0 ? &prims[static_cast<std::size_t>(hit.primitive)] : nullptr;
                Eigen::Vector3d normal = prim ? SurfaceNormal(*prim, xw) : Eigen::Vector3d::UnitZ();
                if (normal.dot(ray.dir) > 0.0) normal = -normal;
                // Shadow ray: does anything lie between the point and the sun?
                bool lit = normal.dot(sun_) > 0.0;
                if (lit && xw.z() < top) {
                    ++ray_id;
                    const Ray shadow{xw + 1e-3 * normal, sun_};
                    const double run = (top - xw.z()) * sun_run_per_metre;
                    shadow_grid.Along(xw.head<2>(), sun_xy, run, [&](const std::vector<int>& cell) {
                        for (const int i : cell) {
                            if (stamp[static_cast<std::size_t>(i)] == ray_id) continue;
                            stamp[static_cast<std::size_t>(i)] = ray_id;
                            if (i == hit.primitive) continue;
                            if (Intersect(prims[static_cast<std::size_t>(i)], shadow, 0.0, 1e9)) {
                                lit = false;
                                return false;
                            }
                        }
                        return true;
                    });
                }
                const double light =
                    camera_.ambient + (1.0 - camera_.ambient) * (lit ? normal.dot(sun_) : 0.0);
                const Colour base = SurfaceColour(Albedo(hit.semantic), hit.semantic, hit.instance,
                                                  prim, xw, seed, camera_.texture);
                const double haze = 1.0 - std::exp(-hit.t / 350.0);
                for (std::size_t c = 0; c < 3; ++c)
                    colour[c] = (1.0 - haze) * base[c] * light * 1.25 + haze * sky[c];
                out.labels[px] = MakeLabel(hit.semantic, hit.instance);
                out.depth[px] = static_cast<float>(hit.t * ray.dir.dot(axis));
            }
            std::uint8_t* o = out.image.At(x, y);
            for (std::size_t c = 0; c < 3; ++c)
                o[c] = static_cast<std::uint8_t>(std::clamp(std::lround(colour[c]), 0L, 255L));
        }
    }
    return out;
}

}  // namespace occ::synth
