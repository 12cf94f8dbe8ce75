#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "occ/camera/Pinhole.hpp"

namespace occ::camera {
namespace {

// KITTI-like: velodyne x forward, y left, z up; camera x right, y down, z forward; the camera
// 0.3 m ahead of the sensor and 0.1 m below it.
Eigen::Matrix4d TestTr() {
    Eigen::Matrix4d tr = Eigen::Matrix4d::Identity();
    tr.topLeftCorner<3, 3>() << 0, -1, 0, 0, 0, -1, 1, 0, 0;
    // t = -R * C with C = (0.3, 0, -0.1) in the velodyne frame.
    tr.topRightCorner<3, 1>() = -tr.topLeftCorner<3, 3>() * Eigen::Vector3d(0.3, 0.0, -0.1);
    return tr;
}

Eigen::Matrix<double, 3, 4> TestP2(double f = 100.0, double cx = 50.0, double cy = 20.0,
                                   double fb = 0.0) {
    Eigen::Matrix<double, 3, 4> p = Eigen::Matrix<double, 3, 4>::Zero();
    p(0, 0) = f;
    p(1, 1) = f;
    p(0, 2) = cx;
    p(1, 2) = cy;
    p(2, 2) = 1.0;
    p(0, 3) = fb;
    return p;
}

TEST(Pinhole, ProjectsAsKittisDevkitDoes) {
    const Pinhole cam(TestP2(), TestTr(), 100, 40);
    // A point 10 m ahead of the camera, 1 m left and 0.5 m up (velodyne frame): camera coords
    // (x, y, z) = (-1, -0.5, 10) -> u = 100 * -1 / 10 + 50 = 40, v = 100 * -0.5 / 10 + 20 = 15.
    const auto p = cam.Project({10.3, 1.0, 0.4});
    ASSERT_TRUE(p.has_value());
    EXPECT_NEAR(p->uv.x(), 40.0, 1e-9);
    EXPECT_NEAR(p->uv.y(), 15.0, 1e-9);
    EXPECT_NEAR(p->depth, 10.0, 1e-9);
    EXPECT_FALSE(cam.Project({-5.0, 0.0, 0.0}).has_value());  // behind the camera
    EXPECT_NEAR((cam.CentreVelo() - Eigen::Vector3d(0.3, 0.0, -0.1)).norm(), 0.0, 1e-12);
}

TEST(Pinhole, TheFourthColumnOfP2MovesTheCentre) {
    // P2's 4th column is f times the camera's offset along x (cam0 frame): 100 * 0.06 = 6.
    const Pinhole cam(TestP2(100.0, 50.0, 20.0, 6.0), TestTr(), 100, 40);
    // Camera x is -y of the velodyne: the centre moves 0.06 m to the right (-y).
    EXPECT_NEAR((cam.CentreVelo() - Eigen::Vector3d(0.3, 0.06, -0.1)).norm(), 0.0, 1e-12);
}

TEST(Pinhole, RaysProjectBackToTheirPixels) {
    const Pinhole cam(TestP2(120.0, 48.5, 19.0, 5.0), TestTr(), 100, 40);
    for (const auto& [u, v] : {std::pair{0.0, 0.0}, {99.0, 39.0}, {48.5, 19.0}, {12.25, 33.5}}) {
        const Eigen::Vector3d p = cam.CentreVelo() + 7.5 * cam.RayVelo(u, v);
        const auto q = cam.Project(p);
        ASSERT_TRUE(q.has_value());
        EXPECT_NEAR(q->uv.x(), u, 1e-9);
        EXPECT_NEAR(q->uv.y(), v, 1e-9);
    }
}

GridSpec SmallGrid() {
    GridSpec g;
    g.origin = {0.0f, -3.2f, -1.6f};
    g.voxel_size = 0.2f;
    g.dims = {64, 32, 16};
    return g;
}

TEST(VisibleVoxelClasses, TheNearestClassVoxelHidesTheOnesBehindIt) {
    const GridSpec g = SmallGrid();
    std::vector<std::uint8_t> ids(static_cast<std::size_t>(g.NumVoxels()), 0);
    // Straight ahead of the camera (centre at y = 0, z = -0.1): a car voxel at x = 5.1 m, a
    // building voxel behind it at x = 9.1 m, and an ignored (255) voxel in front at x = 3.1 m.
    const auto at = [&](float x, float y, float z) -> std::uint8_t& {
        return ids[static_cast<std::size_t>(g.Linear(*g.VoxelOf({x, y, z})))];
    };
    at(5.1f, 0.05f, -0.05f) = 1;
    at(9.1f, 0.05f, -0.05f) = 13;
    at(3.1f, 0.05f, -0.05f) = 255;
    at(9.1f, 1.05f, -0.05f) = 13;  // a building voxel to the left with nothing in front
    const Pinhole cam(TestP2(), TestTr(), 100, 40);
    const std::vector<std::uint8_t> px = VisibleVoxelClasses(ids, g, cam);
    ASSERT_EQ(px.size(), 4000u);
    const auto pixel = [&](const Eigen::Vector3d& p) {
        const auto q = cam.Project(p);
        return px[static_cast<std::size_t>(std::lround(q->uv.y())) * 100 +
                  static_cast<std::size_t>(std::lround(q->uv.x()))];
    };
    EXPECT_EQ(pixel({5.1, 0.1, -0.1}), 1);     // the car, not the building behind it
    EXPECT_EQ(pixel({9.1, 1.1, -0.1}), 13);    // the building where nothing is in front
    EXPECT_EQ(pixel({9.1, -1.5, -0.1}), 255);  // nothing
    const auto count = [&](std::uint8_t c) { return std::count(px.begin(), px.end(), c); };
    EXPECT_GT(count(1), 0);
    EXPECT_GT(count(13), 0);
    EXPECT_GT(count(255), 3000);
}

}  // namespace
}  // namespace occ::camera
