#include "occ/synth/Lidar.hpp"

#include <algorithm>
#include <cmath>

#include "occ/core/Random.hpp"
#include "synth/Culling.hpp"

namespace occ::synth {

using detail::AzimuthBins;
using detail::kTwoPi;

LidarSimulator::LidarSimulator(const SynthConfig& config, const Street& street)
    : lidar_(config.lidar), street_(&street), reflectivity_(65536, config.default_reflectivity) {
    for (const auto& [raw, value] : config.reflectivity) reflectivity_[raw] = value;
    // The ego car below the roof-mounted sensor (sensor frame): the cabin's roof 0.45 m below the
    // sensor, bonnet and boot lower. Steep beams are shadowed behind the car, as on the real car.
    const double ground = -lidar_.height;
    Primitive cabin;
    cabin.center = {-0.5, 0.0, 0.5 * (ground + 0.3 - 0.45)};
    cabin.half = {1.1, 0.8, 0.5 * (-0.45 - (ground + 0.3))};
    Primitive body;
    body.center = {-0.4, 0.0, 0.5 * (ground + 0.3 - 0.85)};
    body.half = {2.3, 0.9, 0.5 * (-0.85 - (ground + 0.3))};
    ego_body_ = {cabin, body};
}

Eigen::Vector3d LidarSimulator::RayDirection(int beam, int step) const {
    const double top = lidar_.elevation_max_deg * M_PI / 180.0;
    const double bottom = lidar_.elevation_min_deg * M_PI / 180.0;
    const double e = lidar_.beams > 1 ? top - (top - bottom) * beam / (lidar_.beams - 1) : top;
    const double a = kTwoPi * step / lidar_.azimuth_steps;
    return {std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e)};
}

SimulatedScan LidarSimulator::Scan(const std::vector<Primitive>& prims,
                                   const Eigen::Isometry3d& sensor_to_world, std::uint64_t seed,
                                   int scan_index, CastMode mode) const {
    const Eigen::Vector3d origin = sensor_to_world.translation();
    const Eigen::Matrix3d rot = sensor_to_world.linear();
    const double reach = lidar_.max_range + 1.0;
    std::vector<int> all(prims.size());
    for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
    const AzimuthBins bins = mode == CastMode::kBinned ? AzimuthBins(prims, origin, reach)
                                                       : AzimuthBins({}, origin, reach);
    std::vector<float> xyzr;
    std::vector<std::uint32_t> labels;
    xyzr.reserve(static_cast<std::size_t>(lidar_.beams * lidar_.azimuth_steps) * 4);
    labels.reserve(static_cast<std::size_t>(lidar_.beams * lidar_.azimuth_steps));
    for (int b = 0; b < lidar_.beams; ++b) {
        for (int j = 0; j < lidar_.azimuth_steps; ++j) {
            const Eigen::Vector3d u = RayDirection(b, j);
            // The ego body blocks the ray (no return) before anything else can be hit.
            const Ray local{Eigen::Vector3d::Zero(), u};
            if (std::any_of(ego_body_.begin(), ego_body_.end(), [&](const Primitive& p) {
                    return Intersect(p, local, 0.0, reach).has_value();
                })) {
                continue;
            }
            const Ray ray{origin, rot * u};
            double best = reach;
            std::uint16_t semantic = 0;
            std::uint16_t instance = 0;
            if (ray.dir.z() < -1e-9) {
                const double t = -origin.z() / ray.dir.z();
                if (t > 0.0 && t < best) {
                    best = t;
                    semantic = street_->GroundLabel((origin + t * ray.dir).head<2>());
                }
            }
            const std::vector<int>& candidates =
                mode == CastMode::kBinned ? bins.For(ray.dir) : all;
            for (const int i : candidates) {
                const Primitive& p = prims[static_cast<std::size_t>(i)];
                if (const auto t = Intersect(p, ray, 0.0, best)) {
                    best = *t;
                    semantic = p.semantic;
                    instance = p.instance;
                }
            }
            if (best >= lidar_.max_range || best < lidar_.min_range) continue;
            // Counter-based randomness of this ray: dropout, outlier, range noise, remission.
            const std::uint64_t ray_id =
                static_cast<std::uint64_t>(b) * 100003u + static_cast<std::uint64_t>(j);
            const auto scan_id = static_cast<std::uint64_t>(scan_index);
            const double frac = best / lidar_.max_range;
            if (UnitDouble(CounterHash(seed, scan_id, ray_id, 0)) <
                lidar_.dropout + lidar_.far_dropout * frac * frac) {
                continue;
            }
            double range =
                best + lidar_.range_noise * Rng::NormalFrom(CounterHash(seed, scan_id, ray_id, 1),
                                                            CounterHash(seed, scan_id, ray_id, 2));
            double refl = reflectivity_[semantic];
            if (UnitDouble(CounterHash(seed, scan_id, ray_id, 3)) < lidar_.outlier_rate) {
                range = lidar_.min_range + (best - lidar_.min_range) *
                                               UnitDouble(CounterHash(seed, scan_id, ray_id, 4));
                semantic = 1;  // outlier
                instance = 0;
                refl = 0.05;
            }
            const Eigen::Vector3f p = (u * range).cast<float>();
            if (InEgoBox(p.x(), p.y())) continue;  // as the official voxelizer's ego filter
            const double jitter = 0.7 + 0.3 * UnitDouble(CounterHash(seed, scan_id, ray_id, 5));
            const float remission = static_cast<float>(std::clamp(refl * jitter, 0.0, 1.0));
            xyzr.insert(xyzr.end(), {p.x(), p.y(), p.z(), remission});
            labels.push_back(MakeLabel(semantic, instance));
        }
    }
    SimulatedScan scan;
    scan.points =
        Eigen::Map<const PointMatrix>(xyzr.data(), static_cast<Eigen::Index>(labels.size()), 4);
    scan.labels = std::move(labels);
    return scan;
}

}  // namespace occ::synth
