#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>

namespace occ::synth {

/// A ray o + t * dir with unit `dir`, t in metres (world frame, double precision).
struct Ray {
    Eigen::Vector3d origin;
    Eigen::Vector3d dir;
};

/// The shapes the synthetic world is built from.
enum class Shape : std::uint8_t {
    kBox,       ///< box rotated about the vertical axis by `yaw`; `half` = half extents
    kCylinder,  ///< vertical cylinder: radius half.x(), z in centre.z() +- half.z()
    kEllipsoid  ///< axis-aligned ellipsoid with radii `half`
};

/// One solid primitive with the label its points get.
struct Primitive {
    Shape shape = Shape::kBox;
    Eigen::Vector3d center = Eigen::Vector3d::Zero();  ///< metres
    Eigen::Vector3d half = Eigen::Vector3d::Ones();    ///< half extents / radii, metres
    double yaw = 0.0;                                  ///< radians about +z (boxes only)
    std::uint16_t semantic = 0;                        ///< raw SemanticKITTI id of its points
    std::uint16_t instance = 0;                        ///< instance id (0 for stuff)

    /// Radius of the vertical cylinder around `center` that holds the primitive (for culling).
    double FootprintRadius() const;
};

/// Smallest t in (t_min, t_max) where the ray enters `p`, if any. A ray starting inside a solid
/// hits it at its exit point's opposite, i.e. not at all: solids are seen from outside only.
std::optional<double> Intersect(const Primitive& p, const Ray& ray, double t_min, double t_max);

/// Outward unit normal of p's surface at (or nearest to) the surface point x: the face of a box,
/// the side or a cap of a cylinder, the gradient of an ellipsoid.
Eigen::Vector3d SurfaceNormal(const Primitive& p, const Eigen::Vector3d& x);

/// Whether point x (world) lies inside p, grown by `margin` metres (boxes and cylinders exactly;
/// ellipsoids by scaled radii).
bool Contains(const Primitive& p, const Eigen::Vector3d& x, double margin = 0.0);

}  // namespace occ::synth
