#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <vector>

#include "occ/camera/Pinhole.hpp"
#include "occ/io/Png.hpp"
#include "occ/synth/Geometry.hpp"
#include "occ/synth/Street.hpp"
#include "occ/synth/SynthConfig.hpp"

namespace occ::synth {

/// One synthetic photograph and what each pixel shows.
struct CameraFrame {
    io::RgbImage image;
    /// Per pixel (row-major): semantic | instance << 16 as in labels/*.label; 0 for the sky.
    std::vector<std::uint32_t> labels;
    /// Per pixel: depth along the optical axis in metres; +infinity for the sky.
    std::vector<float> depth;
};

/// The synthetic left colour camera. Each pixel's ray (through the pixel's centre) is cast into the
/// same world the LiDAR sees, at the scan's time: the ground (labelled by the street) and every
/// primitive. Its colour is the class's albedo, varied per instance (no two cars alike) and per
/// building, with value-noise texture fixed to the surface, Lambertian shading from a sun with
/// hard shadows (a shadow ray to the sun) and an ambient term, a sky gradient, and haze with
/// distance. Everything is a pure function of (config, seed, primitives, pose). Immutable;
/// Render() is thread-safe.
class CameraRenderer {
  public:
    CameraRenderer(const SynthConfig& config, const Street& street);

    CameraFrame Render(const std::vector<Primitive>& primitives,
                       const Eigen::Isometry3d& sensor_to_world, const camera::Pinhole& pinhole,
                       std::uint64_t seed) const;

    /// The base colour of a raw id (moving ids share their class's), before instance variation.
    std::array<double, 3> Albedo(std::uint16_t raw) const;

  private:
    CameraConfig camera_;
    const Street* street_;
    std::vector<std::array<double, 3>> albedo_;  // per raw id
    Eigen::Vector3d sun_;                        // unit, world frame, towards the sun
};

}  // namespace occ::synth
