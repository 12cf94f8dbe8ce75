#include <gtest/gtest.h>

#include <cmath>

#include "occ/synth/Geometry.hpp"

namespace occ::synth {
namespace {

Primitive MakeBox(Eigen::Vector3d c, Eigen::Vector3d h, double yaw = 0.0) {
    Primitive p;
    p.shape = Shape::kBox;
    p.center = c;
    p.half = h;
    p.yaw = yaw;
    return p;
}

TEST(Geometry, BoxHitDistance) {
    const Primitive box = MakeBox({10, 0, 0}, {1, 1, 1});
    const Ray ray{{0, 0, 0}, {1, 0, 0}};
    ASSERT_TRUE(Intersect(box, ray, 0.0, 100.0).has_value());
    EXPECT_NEAR(*Intersect(box, ray, 0.0, 100.0), 9.0, 1e-12);
    EXPECT_FALSE(Intersect(box, ray, 0.0, 8.5).has_value());                // beyond t_max
    EXPECT_FALSE(Intersect(box, Ray{{0, 0, 0}, {-1, 0, 0}}, 0.0, 100.0));   // behind
    EXPECT_FALSE(Intersect(box, Ray{{0, 2.5, 0}, {1, 0, 0}}, 0.0, 100.0));  // beside
    EXPECT_FALSE(Intersect(box, Ray{{10, 0, 0}, {1, 0, 0}}, 0.0, 100.0));   // from inside: unseen
}

TEST(Geometry, RotatedBox) {
    // A 4 x 0.2 x 1 plate rotated by 90 degrees spans y in [-2, 2] at x = 10: a ray along x at
    // y = 1.5 hits its face at x = 10 - 0.1.
    const Primitive plate = MakeBox({10, 0, 0}, {2.0, 0.1, 0.5}, M_PI / 2);
    const auto t = Intersect(plate, Ray{{0, 1.5, 0}, {1, 0, 0}}, 0.0, 100.0);
    ASSERT_TRUE(t.has_value());
    EXPECT_NEAR(*t, 9.9, 1e-9);
    EXPECT_TRUE(Contains(plate, {10, 1.9, 0.4}));
    EXPECT_FALSE(Contains(plate, {11.0, 0, 0}));
    EXPECT_TRUE(Contains(plate, {10.15, 0, 0}, 0.1));
}

TEST(Geometry, CylinderSideAndTop) {
    Primitive pole;
    pole.shape = Shape::kCylinder;
    pole.center = {5, 0, 3};
    pole.half = {0.5, 0.5, 3};  // radius 0.5, z in [0, 6]
    EXPECT_NEAR(*Intersect(pole, Ray{{0, 0, 1}, {1, 0, 0}}, 0, 100), 4.5, 1e-12);
    EXPECT_FALSE(Intersect(pole, Ray{{0, 0, 6.5}, {1, 0, 0}}, 0, 100));  // above it
    // Straight down onto the top cap.
    EXPECT_NEAR(*Intersect(pole, Ray{{5.2, 0, 10}, {0, 0, -1}}, 0, 100), 4.0, 1e-12);
    // Diagonal ray hitting the side at height 1: from (0,0,0) toward (4.5, 0, 1).
    const Eigen::Vector3d d = Eigen::Vector3d(4.5, 0, 1).normalized();
    EXPECT_NEAR(*Intersect(pole, Ray{{0, 0, 0}, d}, 0, 100), std::sqrt(4.5 * 4.5 + 1.0), 1e-9);
}

TEST(Geometry, Ellipsoid) {
    Primitive crown;
    crown.shape = Shape::kEllipsoid;
    crown.center = {0, 10, 5};
    crown.half = {2, 3, 1};
    EXPECT_NEAR(*Intersect(crown, Ray{{0, 0, 5}, {0, 1, 0}}, 0, 100), 7.0, 1e-12);
    EXPECT_NEAR(*Intersect(crown, Ray{{0, 10, 0}, {0, 0, 1}}, 0, 100), 4.0, 1e-12);
    EXPECT_FALSE(Intersect(crown, Ray{{0, 10, 5}, {0, 0, 1}}, 0, 100));  // from inside
    EXPECT_TRUE(Contains(crown, {1.9, 10, 5}));
    EXPECT_FALSE(Contains(crown, {0, 10, 6.2}));
}

}  // namespace
}  // namespace occ::synth
