#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "occ/io/PointCloudIo.hpp"
#include "occ/synth/Geometry.hpp"
#include "occ/synth/Street.hpp"
#include "occ/synth/SynthConfig.hpp"

namespace occ::synth {

/// One simulated scan: points in the sensor (velodyne) frame and their SemanticKITTI labels.
struct SimulatedScan {
    PointMatrix points;
    std::vector<std::uint32_t> labels;
};

/// How rays find the primitives they may hit.
enum class CastMode : std::uint8_t {
    kBinned,     ///< primitives bucketed by the azimuth interval they cover (fast path)
    kBruteForce  ///< every primitive for every ray (the reference the fast path is tested against)
};

/// A 64-beam spinning LiDAR ray-cast against a set of world-frame primitives and the flat ground
/// (z = 0, labelled by the street). All randomness (range noise, dropouts, outliers) is
/// counter-based on (seed, scan, ray), so a scan does not depend on threads or order.
/// Immutable; Scan() is thread-safe.
class LidarSimulator {
  public:
    LidarSimulator(const SynthConfig& config, const Street& street);

    /// The scan seen from `sensor_to_world` (velodyne frame -> world) among `primitives`.
    SimulatedScan Scan(const std::vector<Primitive>& primitives,
                       const Eigen::Isometry3d& sensor_to_world, std::uint64_t seed, int scan_index,
                       CastMode mode = CastMode::kBinned) const;

    /// Unit direction of ray (beam, step) in the sensor frame; beam 0 is the top beam.
    Eigen::Vector3d RayDirection(int beam, int step) const;
    /// The ego vehicle's body in the sensor frame (it blocks rays and returns nothing).

  private:
    LidarConfig lidar_;
    const Street* street_;
    std::vector<double> reflectivity_;  // per raw id
    std::vector<Primitive> ego_body_;
};

/// Whether a sensor-frame point lies in the official voxelizer's ego box (-2 < x < 3, |y| < 2).
inline bool InEgoBox(float x, float y) { return x > -2.0f && x < 3.0f && y > -2.0f && y < 2.0f; }

}  // namespace occ::synth
