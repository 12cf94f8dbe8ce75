// The viz outputs checked for content, each read back by code that is not the writer's: a PCD
// round trip (PCL's reader against our writer's fields), the mesh's face and vertex counts parsed
// from the PLY header against a count made here by hand, and bird's-eye pixel colours decoded by
// tests/viz/png_pixel.py (the standard library's zlib and the PNG filters) against the official
// colour map (tests/data/semantic-kitti-api/semantic-kitti.yaml, BGR there, RGB in the PNG).
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "TestUtil.hpp"
#include "occ/io/ClassTableIo.hpp"
#include "occ/viz/Mesh.hpp"
#include "occ/viz/PcdExport.hpp"
#include "occ/viz/Render.hpp"

namespace occ::viz {
namespace {

namespace fs = std::filesystem;

GridSpec SmallGrid() {
    GridSpec g;
    g.dims = {8, 6, 4};
    g.voxel_size = 0.5f;
    g.origin = {0.f, -1.5f, -1.f};
    return g;
}

TEST(Pcd, RoundTripKeepsPointsAndFullLabels) {
    test::TempDir d;
    std::vector<fusion::FusedPoint> points;
    for (int n = 0; n < 1000; ++n) {
        fusion::FusedPoint p;
        p.x = 0.25f * static_cast<float>(n) - 40.f;
        p.y = -0.125f * static_cast<float>(n % 97);
        p.z = 1e-3f * static_cast<float>(n * n % 1013) - 0.5f;
        // raw semantic id in the low 16 bits, instance id in the high 16 (up to 0xFFFF)
        p.label = static_cast<std::uint32_t>(n % 260) | (static_cast<std::uint32_t>(n * 67) << 16);
        points.push_back(p);
    }
    points.back().label = 0xFFFF00FCu;  // instance 65535, moving-car 252
    WriteLabelledPcd(d / "c.pcd", points);
    const std::vector<fusion::FusedPoint> back = ReadLabelledPcd(d / "c.pcd");
    ASSERT_EQ(back.size(), points.size());
    for (std::size_t n = 0; n < points.size(); ++n) {
        EXPECT_EQ(back[n].x, points[n].x) << n;
        EXPECT_EQ(back[n].y, points[n].y) << n;
        EXPECT_EQ(back[n].z, points[n].z) << n;
        EXPECT_EQ(back[n].label, points[n].label) << n;
    }
    // The header is PCL's PointXYZL, binary.
    std::ifstream in((d / "c.pcd").string(), std::ios::binary);
    std::string header((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_NE(header.find("FIELDS x y z label"), std::string::npos);
    EXPECT_NE(header.find("POINTS 1000"), std::string::npos);
    EXPECT_NE(header.find("DATA binary"), std::string::npos);
}

// "element vertex N" / "element face N" of a PLY header.
std::pair<long, long> PlyCounts(const fs::path& ply) {
    std::ifstream in(ply.string(), std::ios::binary);
    std::string line;
    long vertices = -1, faces = -1;
    while (std::getline(in, line) && line != "end_header") {
        std::istringstream s(line);
        std::string a, b;
        long n = 0;
        if (s >> a >> b >> n && a == "element") (b == "vertex" ? vertices : faces) = n;
    }
    return {vertices, faces};
}

TEST(Mesh, OneQuadPerExposedFaceOfAKnownGrid) {
    const GridSpec g = SmallGrid();
    std::vector<std::uint8_t> labels(static_cast<std::size_t>(g.NumVoxels()), 0);
    const auto at = [&](int i, int j, int k) -> std::uint8_t& {
        return labels[static_cast<std::size_t>(g.Linear(i, j, k))];
    };
    at(1, 1, 1) = 1;  // alone: 6 exposed faces
    at(4, 2, 1) = 9;  // a pair along x: 2 * 6 - 2 shared = 10
    at(5, 2, 1) = 9;
    at(6, 4, 2) = 255;  // ignored and empty voxels are not drawn
    at(1, 4, 2) = 0;
    // An L of three, along x then y: 3 * 6 - 2 * 2 shared = 14 (all away from the grid's border)
    at(1, 3, 2) = 4;
    at(2, 3, 2) = 4;
    at(2, 4, 2) = 4;
    test::TempDir d;
    const std::size_t triangles = WriteVoxelMesh(labels, g, io::DefaultClassTable(), d / "m.ply");
    const long quads = 6 + 10 + 14;
    EXPECT_EQ(triangles, static_cast<std::size_t>(2 * quads));
    const auto [vertices, faces] = PlyCounts(d / "m.ply");
    EXPECT_EQ(faces, 2 * quads);
    EXPECT_EQ(vertices, 4 * quads);
}

TEST(Render, BirdsEyePixelsAreTheOfficialColoursOfTheHighestVoxel) {
    const GridSpec g = SmallGrid();
    std::vector<std::uint8_t> labels(static_cast<std::size_t>(g.NumVoxels()), 255);
    const auto at = [&](int i, int j, int k) -> std::uint8_t& {
        return labels[static_cast<std::size_t>(g.Linear(i, j, k))];
    };
    at(2, 3, 0) = 9;  // road below a car: the car is seen
    at(2, 3, 2) = 1;
    at(5, 1, 0) = 9;  // road alone
    at(7, 0, 1) = 0;  // evaluated empty column
    test::TempDir d;
    const int scale = 2;
    RenderBirdsEye(labels, g, io::DefaultClassTable(), d / "b.png", scale);
    // Pixel of column (i, j): row (nx - 1 - i) * scale, col (ny - 1 - j) * scale (x up, y left).
    const auto pixel = [&](int i, int j) {
        return std::to_string((g.dims[0] - 1 - i) * scale) + " " +
               std::to_string((g.dims[1] - 1 - j) * scale + 1);
    };
    const std::string cmd = "/usr/bin/python3 " + std::string(OCCNL_TESTS_DIR) +
                            "/viz/png_pixel.py " + (d / "b.png").string() + " " + pixel(2, 3) +
                            " " + pixel(5, 1) + " " + pixel(7, 0) + " " + pixel(0, 0) + " > " +
                            (d / "px.txt").string();
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
    std::ifstream in((d / "px.txt").string());
    std::string size, car, road, empty, nothing;
    std::getline(in, size);
    std::getline(in, car);
    std::getline(in, road);
    std::getline(in, empty);
    std::getline(in, nothing);
    EXPECT_EQ(size, "size 12 16");  // ny * scale wide, nx * scale high
    EXPECT_EQ(car, "100 150 245");  // color_map 10 (car): BGR [245, 150, 100]
    EXPECT_EQ(road, "255 0 255");   // color_map 40 (road): BGR [255, 0, 255]
    EXPECT_EQ(empty, "48 48 48");   // evaluated empty: dark grey
    EXPECT_EQ(nothing, "0 0 0");    // nothing evaluated: black
}

}  // namespace
}  // namespace occ::viz
