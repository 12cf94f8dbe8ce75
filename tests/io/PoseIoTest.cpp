#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "TestUtil.hpp"
#include "occ/io/PoseIo.hpp"

namespace occ::io {
namespace {

// KITTI-like calibration: velodyne (x fwd, y left, z up) -> cam0 (x right, y down, z fwd), i.e.
// x_cam = -y_velo, y_cam = -z_velo, z_cam = x_velo, plus a translation t = (0.1, -0.2, 0.3).
Eigen::Matrix4f HandTr() {
    Eigen::Matrix4f tr;
    tr << 0, -1, 0, 0.1f,  //
        0, 0, -1, -0.2f,   //
        1, 0, 0, 0.3f,     //
        0, 0, 0, 1;
    return tr;
}

TEST(VelodynePose, PureForwardMotion) {
    // Moving 10 m along cam z (forward) is moving 10 m along velodyne x, whatever Tr's translation.
    Eigen::Matrix4f P = Eigen::Matrix4f::Identity();
    P(2, 3) = 10.0f;
    const Eigen::Matrix4f T = VelodynePose(P, HandTr());
    Eigen::Matrix4f expect = Eigen::Matrix4f::Identity();
    expect(0, 3) = 10.0f;
    EXPECT_TRUE(T.isApprox(expect, 1e-6f)) << T;
}

TEST(VelodynePose, HandComputedRotationAndTranslation) {
    // P = [Ry(90 deg) | d], d = (1, 2, 3). By hand: T = [R^T A R | R^T((A - I) t + d)] with
    // R^T A R = [[0,1,0],[-1,0,0],[0,0,1]] (a -90 deg yaw in the velodyne frame) and
    // (A - I) t + d = (1.2, 2, 2.6) -> R^T (1.2, 2, 2.6) = (2.6, -1.2, -2).
    Eigen::Matrix4f P;
    P << 0, 0, 1, 1,  //
        0, 1, 0, 2,   //
        -1, 0, 0, 3,  //
        0, 0, 0, 1;
    Eigen::Matrix4f expect;
    expect << 0, 1, 0, 2.6f,  //
        -1, 0, 0, -1.2f,      //
        0, 0, 1, -2.0f,       //
        0, 0, 0, 1;
    EXPECT_TRUE(VelodynePose(P, HandTr()).isApprox(expect, 1e-6f)) << VelodynePose(P, HandTr());
}

TEST(Poses, ReadGoldenText) {
    test::TempDir dir;
    test::WriteText(
        dir / "poses.txt",
        "1.000000e+00 9.043680e-12 2.326809e-11 5.551115e-17 9.043683e-12 1.000000e+00 "
        "2.392370e-10 3.330669e-16 2.326810e-11 2.392370e-10 9.999999e-01 -4.440892e-16\n"
        "1 0 0 0.5 0 1 0 -0.25 0 0 1 2\n");
    const auto poses = ReadPoses(dir / "poses.txt");
    ASSERT_EQ(poses.size(), 2u);
    EXPECT_EQ(poses[0](0, 1), 9.043680e-12f);
    EXPECT_EQ(poses[0](2, 2), 9.999999e-01f);
    EXPECT_EQ(poses[0](3, 3), 1.0f);
    EXPECT_EQ(poses[1](0, 3), 0.5f);
    EXPECT_EQ(poses[1](1, 3), -0.25f);
    EXPECT_EQ(poses[1](2, 3), 2.0f);
    EXPECT_EQ(poses[1].row(3), Eigen::RowVector4f(0, 0, 0, 1));
}

TEST(Poses, RoundTripIsExactInFloat32) {
    test::TempDir dir;
    std::vector<Eigen::Matrix4d> poses(3, Eigen::Matrix4d::Identity());
    poses[1](0, 3) = 0.1;
    poses[2](1, 3) = -123.456789012345;
    WritePoses(dir / "poses.txt", poses);
    const auto back = ReadPoses(dir / "poses.txt");
    ASSERT_EQ(back.size(), 3u);
    EXPECT_EQ(back[1](0, 3), 0.1f);
    EXPECT_EQ(back[2](1, 3), static_cast<float>(-123.456789012345));
}

TEST(Poses, ErrorsNameTheLine) {
    test::TempDir dir;
    fs::create_directories(dir / "08");
    test::WriteText(dir / "08/poses.txt", "1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 0 0 1 0 0 0 0 1\n");
    EXPECT_EQ(test::ErrorOf([&] { ReadPoses(dir / "08/poses.txt"); }),
              "08/poses.txt line 2: 11 numbers, expected 12 (3x4 row-major)");
    test::WriteText(dir / "08/poses.txt", "1 0 0 0 0 1 0 0 0 0 1 zero\n");
    EXPECT_EQ(test::ErrorOf([&] { ReadPoses(dir / "08/poses.txt"); }),
              "08/poses.txt line 1: 'zero' is not a number");
    EXPECT_NE(test::ErrorOf([&] { ReadPoses(dir / "08/none.txt"); }).find("cannot open"),
              std::string::npos);
}

TEST(Poses, NonRigidRotationsAreErrors) {
    test::TempDir dir;
    fs::create_directories(dir / "08");
    // A rotation about z by 30 degrees, exact to the printed digits: accepted.
    const double c = std::cos(M_PI / 6), s = std::sin(M_PI / 6);
    char rigid[256];
    std::snprintf(rigid, sizeof rigid, "%.9e %.9e 0 1 %.9e %.9e 0 2 0 0 1 3\n", c, -s, s, c);
    test::WriteText(dir / "08/poses.txt", std::string("1 0 0 0 0 1 0 0 0 0 1 0\n") + rigid);
    EXPECT_EQ(ReadPoses(dir / "08/poses.txt").size(), 2u);
    // The same with its rotation doubled (2R: R^T R = 4 I), a shear, and a mirror: errors naming
    // the line.
    char doubled[256];
    std::snprintf(doubled, sizeof doubled, "%.9e %.9e 0 1 %.9e %.9e 0 2 0 0 2 3\n", 2 * c, -2 * s,
                  2 * s, 2 * c);
    for (const std::string& line :
         {std::string(doubled), std::string("1 0.01 0 0 0 1 0 0 0 0 1 0\n"),
          std::string("-1 0 0 0 0 1 0 0 0 0 1 0\n")}) {
        test::WriteText(dir / "08/poses.txt", std::string("1 0 0 0 0 1 0 0 0 0 1 0\n") + line);
        const std::string e = test::ErrorOf([&] { ReadPoses(dir / "08/poses.txt"); });
        EXPECT_NE(e.find("08/poses.txt line 2: the rotation is not orthonormal"), std::string::npos)
            << line << " -> " << e;
    }
    // 1e-4 off (within the stated tolerance of 1e-3) is accepted: printed digits are not exact.
    test::WriteText(dir / "08/poses.txt", "1.0001 0 0 0 0 1 0 0 0 0 1 0\n");
    EXPECT_EQ(ReadPoses(dir / "08/poses.txt").size(), 1u);
}

TEST(Calib, ReadKittiCalib) {
    test::TempDir dir;
    test::WriteText(
        dir / "calib.txt",
        "P0: 7.188560e+02 0 6.071928e+02 0 0 7.188560e+02 1.852157e+02 0 0 0 1 0\n"
        "P1: 7.188560e+02 0 6.071928e+02 -3.861448e+02 0 7.188560e+02 1.852157e+02 0 0 0 1 0\n"
        "Tr: 0 -1 0 0.1 0 0 -1 -0.2 1 0 0 0.3\n");
    const Calib c = ReadCalib(dir / "calib.txt");
    EXPECT_EQ(c.keys, (std::vector<std::string>{"P0", "P1", "Tr"}));
    EXPECT_EQ(c.matrices.at("P1")(0, 3), -3.861448e+02f);
    EXPECT_TRUE(c.Tr().isApprox(HandTr()));
    WriteCalib(dir / "copy.txt", c);
    const Calib back = ReadCalib(dir / "copy.txt");
    EXPECT_EQ(back.keys, c.keys);
    EXPECT_EQ(back.matrices.at("P0"), c.matrices.at("P0"));
    EXPECT_EQ(back.Tr(), c.Tr());
}

TEST(Calib, Errors) {
    test::TempDir dir;
    test::WriteText(dir / "calib.txt", "P0: 1 0 0 0 0 1 0 0 0 0 1 0\n");
    EXPECT_NE(
        test::ErrorOf([&] { ReadCalib(dir / "calib.txt"); })
            .find("no 'Tr:' line (velodyne -> camera calibration). The calib.txt of KITTI's image "
                  "archives (data_odometry_color / _gray) has none: use SemanticKITTI's calib.txt"),
        std::string::npos);
    test::WriteText(dir / "calib.txt", "Tr 1 0 0 0 0 1 0 0 0 0 1 0\n");
    EXPECT_NE(test::ErrorOf([&] {
                  ReadCalib(dir / "calib.txt");
              }).find("line 1: expected 'KEY: 12 numbers'"),
              std::string::npos);
    test::WriteText(dir / "calib.txt", "Tr: 0 0 0 0 0 0 0 0 0 0 0 0\n");
    EXPECT_NE(test::ErrorOf([&] {
                  ReadCalib(dir / "calib.txt");
              }).find("calib.txt line 1: the rotation is not orthonormal"),
              std::string::npos);
}

TEST(Times, ReadAndValidate) {
    test::TempDir dir;
    test::WriteText(dir / "times.txt", "0.000000e+00\n1.037359e-01\n2.073381e-01\n");
    const auto t = ReadTimes(dir / "times.txt");
    ASSERT_EQ(t.size(), 3u);
    EXPECT_DOUBLE_EQ(t[1], 0.1037359);
    test::WriteText(dir / "times.txt", "0.2\n0.1\n");
    EXPECT_NE(test::ErrorOf([&] {
                  ReadTimes(dir / "times.txt");
              }).find("line 2: time 0.1 is before the previous 0.2"),
              std::string::npos);
    test::WriteText(dir / "times.txt", "0.1 0.2\n");
    EXPECT_NE(test::ErrorOf([&] { ReadTimes(dir / "times.txt"); }).find("2 numbers, expected 1"),
              std::string::npos);
    WriteTimes(dir / "w.txt", {0.0, 0.1, 0.2});
    EXPECT_EQ(ReadTimes(dir / "w.txt"), (std::vector<double>{0.0, 0.1, 0.2}));
}

}  // namespace
}  // namespace occ::io
