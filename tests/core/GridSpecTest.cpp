#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "occ/core/Error.hpp"
#include "occ/core/GridSpec.hpp"

namespace occ {
namespace {

TEST(GridSpec, SemanticKittiDefaults) {
    const GridSpec g = GridSpec::SemanticKitti();
    EXPECT_EQ(g.dims, (std::array<int, 3>{256, 256, 32}));
    EXPECT_EQ(g.voxel_size, 0.2f);
    EXPECT_EQ(g.origin, Eigen::Vector3f(0.0f, -25.6f, -2.0f));
    EXPECT_EQ(g.NumVoxels(), 2097152);
    EXPECT_EQ(g.PackedBytes(), 262144u);  // spec: .bin/.invalid/.occluded are 262,144 bytes
}

TEST(GridSpec, LinearIndexIsCOrderZFastest) {
    const GridSpec g;
    // n = (i*256 + j)*32 + k, computed by hand.
    EXPECT_EQ(g.Linear(0, 0, 0), 0);
    EXPECT_EQ(g.Linear(0, 0, 1), 1);
    EXPECT_EQ(g.Linear(0, 1, 0), 32);
    EXPECT_EQ(g.Linear(1, 0, 0), 8192);
    EXPECT_EQ(g.Linear(255, 255, 31), 2097151);
    EXPECT_EQ(g.Linear(3, 7, 11), 3 * 8192 + 7 * 32 + 11);
    for (std::int64_t n : {std::int64_t{0}, std::int64_t{1}, std::int64_t{8191}, std::int64_t{8192},
                           std::int64_t{123457}, std::int64_t{2097151}}) {
        EXPECT_EQ(g.Linear(g.Unravel(n)), n);
    }
    EXPECT_EQ(g.Unravel(2097151), (VoxelIndex{255, 255, 31}));
}

TEST(GridSpec, VoxelOfCorners) {
    const GridSpec g;
    EXPECT_EQ(g.VoxelOf({0.0f, -25.6f, -2.0f}), (VoxelIndex{0, 0, 0}));
    EXPECT_EQ(g.VoxelOf({51.19f, 25.59f, 4.39f}), (VoxelIndex{255, 255, 31}));
    EXPECT_EQ(g.VoxelOf({0.1f, 0.1f, 0.1f}), (VoxelIndex{0, 128, 10}));
    // Upper faces are outside.
    EXPECT_FALSE(g.VoxelOf({51.2f, 0.0f, 0.0f}).has_value());
    EXPECT_FALSE(g.VoxelOf({10.0f, 25.6f, 0.0f}).has_value());
    EXPECT_FALSE(g.VoxelOf({10.0f, 0.0f, 4.4f}).has_value());
    // Below the lower faces.
    EXPECT_FALSE(g.VoxelOf({-0.001f, 0.0f, 0.0f}).has_value());
    EXPECT_FALSE(g.VoxelOf({1.0f, -25.7f, 0.0f}).has_value());
    EXPECT_FALSE(g.VoxelOf({1.0f, 0.0f, -2.01f}).has_value());
    const float nan = std::numeric_limits<float>::quiet_NaN();
    EXPECT_FALSE(g.VoxelOf({nan, 0.0f, 0.0f}).has_value());
    EXPECT_FALSE(g.VoxelOf({std::numeric_limits<float>::infinity(), 0.0f, 0.0f}).has_value());
}

TEST(GridSpec, VoxelOfUsesFloat32Floor) {
    const GridSpec g;
    // Independent float32 evaluation of floor((p - origin) / 0.2f) on a boundary-ish value.
    const float x = 0.6f;
    const int expect = static_cast<int>(std::floor((x - 0.0f) / 0.2f));
    EXPECT_EQ((*g.VoxelOf({x, 0.0f, 0.0f}))[0], expect);
    const float y = -25.4f;
    const int expect_j = static_cast<int>(std::floor((y - (-25.6f)) / 0.2f));
    EXPECT_EQ((*g.VoxelOf({1.0f, y, 0.0f}))[1], expect_j);
}

TEST(GridSpec, CenterIsMidVoxel) {
    const GridSpec g;
    const Eigen::Vector3f c = g.Center({0, 0, 0});
    EXPECT_FLOAT_EQ(c.x(), 0.1f);
    EXPECT_FLOAT_EQ(c.y(), -25.5f);
    EXPECT_FLOAT_EQ(c.z(), -1.9f);
    EXPECT_EQ(g.VoxelOf(g.Center({17, 200, 31})), (VoxelIndex{17, 200, 31}));
}

TEST(GridSpec, OtherGrids) {
    GridSpec g;
    g.voxel_size = 0.4f;
    g.dims = {128, 128, 16};
    EXPECT_EQ(g.NumVoxels(), 128 * 128 * 16);
    EXPECT_EQ(g.VoxelOf({51.0f, 25.5f, 4.3f}), (VoxelIndex{127, 127, 15}));
    EXPECT_EQ(g.Linear(1, 0, 0), 128 * 16);
    GridSpec odd;
    odd.dims = {3, 5, 7};
    EXPECT_EQ(odd.PackedBytes(), 14u);  // ceil(105 / 8)
}

TEST(GridSpec, ValidateRejectsNonsense) {
    GridSpec g;
    g.voxel_size = 0.0f;
    EXPECT_THROW(g.Validate(), Error);
    g.voxel_size = 0.2f;
    g.dims = {256, 0, 32};
    EXPECT_THROW(g.Validate(), Error);
    EXPECT_NO_THROW(GridSpec().Validate());
}

}  // namespace
}  // namespace occ
