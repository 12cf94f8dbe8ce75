#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <map>

#include "TestUtil.hpp"
#include "occ/camera/Augment.hpp"
#include "occ/io/PointCloudIo.hpp"
#include "occ/synth/Scenario.hpp"

namespace occ::camera {
namespace {

TEST(ImageAug, ComposesResizeCropFlipAndRotationAsBevdet) {
    ImageAug a;
    a.resize = 2.0;
    a.crop_x = 10;
    a.crop_y = 4;
    ComposeImageAug(a, 100, 40);
    EXPECT_NEAR((a.Apply({7.0, 3.0}) - Eigen::Vector2d(4.0, 2.0)).norm(), 0.0, 1e-12);
    a.flip = true;  // x -> W - x after the crop
    ComposeImageAug(a, 100, 40);
    EXPECT_NEAR((a.Apply({7.0, 3.0}) - Eigen::Vector2d(96.0, 2.0)).norm(), 0.0, 1e-12);
    a.flip = false;
    a.rotate_deg = 90.0;  // about the output's centre (50, 20), BEVDet's get_rot sense
    ComposeImageAug(a, 100, 40);
    // (4, 2) relative to the centre is (-46, -18); get_rot(90 deg) = [[0, 1], [-1, 0]] -> (-18,
    // 46).
    EXPECT_NEAR((a.Apply({7.0, 3.0}) - Eigen::Vector2d(32.0, 66.0)).norm(), 0.0, 1e-9);
}

TEST(ImageAug, EvaluationResizesToTheWidthAndKeepsTheBottomRowsCentred) {
    ImageAugConfig c;  // 1280 x 384
    const ImageAug a = SampleImageAug(c, 1241, 376, false, 7);
    EXPECT_DOUBLE_EQ(a.resize, 1280.0 / 1241.0);
    // int(1241 * (1280 / 1241)) is 1279 in double precision, in Python as here: ProtoOcc's input
    // then has one black column at the right.
    EXPECT_EQ(a.resize_w, 1279);
    EXPECT_EQ(a.resize_h, static_cast<int>(376 * (1280.0 / 1241.0)));  // 387
    EXPECT_EQ(a.crop_y, a.resize_h - 384);
    EXPECT_EQ(a.crop_x, 0);
    EXPECT_FALSE(a.flip);
    EXPECT_EQ(a.rotate_deg, 0.0);
}

TEST(ImageAug, TrainingDrawsEveryParameterInItsRangeAndThePureKeyRepeatsIt) {
    ImageAugConfig c;
    int flips = 0;
    double lo = 1e9, hi = -1e9;
    for (std::uint64_t key = 0; key < 400; ++key) {
        const ImageAug a = SampleImageAug(c, 1226, 370, true, key);
        const double base = 1280.0 / 1226.0;
        EXPECT_GE(a.resize, base - 0.06);
        EXPECT_LT(a.resize, base + 0.11);
        EXPECT_GE(a.crop_x, 0);
        EXPECT_LE(a.crop_x, std::max(0, a.resize_w - 1280));
        EXPECT_EQ(a.crop_y, static_cast<int>(a.resize_h) - 384);
        EXPECT_LE(std::abs(a.rotate_deg), 5.4);
        lo = std::min(lo, a.rotate_deg);
        hi = std::max(hi, a.rotate_deg);
        flips += a.flip ? 1 : 0;
        const ImageAug again = SampleImageAug(c, 1226, 370, true, key);
        EXPECT_EQ(again.post_rot, a.post_rot);
        EXPECT_EQ(again.post_tran, a.post_tran);
    }
    EXPECT_GT(flips, 150);
    EXPECT_LT(flips, 250);
    EXPECT_LT(lo, -4.5);
    EXPECT_GT(hi, 4.5);
}

TEST(Bda, TheMatrixMapsEachVoxelCentreToItsFlippedVoxel) {
    const GridSpec g = GridSpec::SemanticKitti();
    for (int mask = 0; mask < 8; ++mask) {
        const bool fx = mask & 1, fy = mask & 2, fz = mask & 4;
        const Eigen::Matrix4d m = BdaMatrix(g, fx, fy, fz);
        for (const VoxelIndex& v :
             {VoxelIndex{0, 0, 0}, VoxelIndex{17, 200, 31}, VoxelIndex{255, 3, 9}}) {
            const Eigen::Vector4d c(g.Center(v).x(), g.Center(v).y(), g.Center(v).z(), 1.0);
            const VoxelIndex f{fx ? 255 - v[0] : v[0], fy ? 255 - v[1] : v[1],
                               fz ? 31 - v[2] : v[2]};
            const Eigen::Vector3d want = g.Center(f).cast<double>();
            EXPECT_NEAR(((m * c).head<3>() - want).norm(), 0.0, 1e-5) << mask;
        }
    }
    // FlipVoxels moves a label as the matrix moves its voxel.
    GridSpec small;
    small.dims = {4, 3, 2};
    std::vector<std::uint8_t> labels(24, 0);
    labels[static_cast<std::size_t>(small.Linear(0, 1, 0))] = 9;
    BdaAug b;
    b.flip_x = b.flip_z = true;
    const std::vector<std::uint8_t> out = FlipVoxels(labels, small, b);
    EXPECT_EQ(out[static_cast<std::size_t>(small.Linear(3, 1, 1))], 9);
    EXPECT_EQ(std::count(out.begin(), out.end(), 9), 1);
}

// A small class image of the synthetic world: train ids per pixel of the tiny preset's camera.
struct ClassView {
    Pinhole camera;
    std::vector<std::uint8_t> classes;
};

ClassView SyntheticClassView() {
    const synth::Scenario sc(synth::LoadSynthPreset("tiny"), 3, 1);
    const synth::CameraFrame f = sc.Photograph(0);
    std::vector<std::uint8_t> classes(f.labels.size());
    std::map<std::uint16_t, std::uint8_t> ids;
    for (std::size_t i = 0; i < f.labels.size(); ++i) {
        const std::uint16_t raw = SemanticOf(f.labels[i]);
        classes[i] = ids.emplace(raw, static_cast<std::uint8_t>(ids.size() + 1)).first->second;
    }
    return {sc.Camera(), classes};
}

TEST(Augmentation, AVoxelCentreLandsOnTheSameContentBeforeAndAfterEachAugmentation) {
    const ClassView view = SyntheticClassView();
    const int w_in = view.camera.Width(), h_in = view.camera.Height();
    const GridSpec g = GridSpec::SemanticKitti();
    ImageAugConfig c;
    c.width = 320;  // a test-sized input: about the tiny camera's own size
    c.height = 96;
    for (std::uint64_t key = 0; key < 6; ++key) {
        const ImageAug aug = SampleImageAug(c, w_in, h_in, true, key);
        const BdaAug bda = SampleBda(g, true, key);
        const std::vector<std::uint8_t> warped =
            WarpLabels(view.classes, w_in, h_in, aug, c.width, c.height);
        const Eigen::Matrix4d undo = bda.matrix.inverse();
        long same = 0, compared = 0;
        for (int i = 0; i < 256; i += 3) {
            for (int j = 0; j < 256; j += 3) {
                for (int k = 0; k < 32; k += 2) {
                    // The centre as the augmented sample holds it (in the flipped grid) ...
                    const Eigen::Vector3d x = g.Center({i, j, k}).cast<double>();
                    const Eigen::Vector3d x_aug = (bda.matrix * x.homogeneous()).head<3>();
                    // ... projected through the augmented camera, and the original.
                    const auto p_aug = view.camera.Project((undo * x_aug.homogeneous()).head<3>());
                    const auto p = view.camera.Project(x);
                    if (!p || !p_aug) continue;
                    const Eigen::Vector2d q = aug.Apply(p_aug->uv);
                    const long u = std::lround(p->uv.x()), v = std::lround(p->uv.y());
                    const long ua = std::lround(q.x()), va = std::lround(q.y());
                    if (u < 0 || v < 0 || u >= w_in || v >= h_in) continue;
                    if (ua < 0 || va < 0 || ua >= c.width || va >= c.height) continue;
                    const std::uint8_t before =
                        view.classes[static_cast<std::size_t>(v * w_in + u)];
                    const std::uint8_t after = warped[static_cast<std::size_t>(va * c.width + ua)];
                    if (after == 255) continue;  // outside the input after a rotation
                    ++compared;
                    same += before == after ? 1 : 0;
                }
            }
        }
        ASSERT_GT(compared, 20000) << key;
        // Nearest-pixel rounding on both sides differs at class edges only.
        EXPECT_GE(static_cast<double>(same) / static_cast<double>(compared), 0.97)
            << "key " << key << ": " << same << " of " << compared;
    }
}

TEST(DepthTargets, AgreeWithAnIndependentNumpyRestatement) {
    const synth::Scenario sc(synth::LoadSynthPreset("tiny"), 5, 1);
    const PointMatrix pts = sc.Scan(0).points;
    const Pinhole cam = sc.Camera();
    ImageAugConfig c;
    c.width = 320;
    c.height = 96;
    const test::TempDir dir;
    io::WriteVelodyne(dir / "points.bin", pts);
    // Keys 0-3 with ProtoOcc's SemanticKITTI bin edges (half a step), 4-5 with BEVDet's (a step).
    for (std::uint64_t key : {0u, 1u, 2u, 3u, 4u, 5u}) {
        const ImageAug aug = SampleImageAug(c, cam.Width(), cam.Height(), key > 0, key);
        DepthBins bins;
        bins.patch = 16;
        if (key >= 4) bins.target_offset = 1.0;
        const std::vector<std::int16_t> ours = DepthTargets(pts, cam, aug, c.width, c.height, bins);
        {
            std::ofstream m(dir / "matrices.txt");
            m.precision(17);
            for (int r = 0; r < 3; ++r)
                for (int q = 0; q < 4; ++q) m << cam.P2()(r, q) << ' ';
            m << '\n';
            for (int r = 0; r < 4; ++r)
                for (int q = 0; q < 4; ++q) m << cam.Tr()(r, q) << ' ';
            m << '\n';
            for (int r = 0; r < 3; ++r)
                for (int q = 0; q < 3; ++q) m << aug.post_rot(r, q) << ' ';
            m << '\n'
              << aug.post_tran.x() << ' ' << aug.post_tran.y() << ' ' << aug.post_tran.z() << '\n';
            m << c.width << ' ' << c.height << ' ' << bins.patch << ' ' << bins.d_min << ' '
              << bins.d_max << ' ' << bins.step << ' ' << bins.target_offset << '\n';
        }
        const std::string cmd = "/usr/bin/python3 " + std::string(OCCNL_TESTS_DIR) +
                                "/camera/depth_oracle.py " + (dir / "points.bin").string() + " " +
                                (dir / "matrices.txt").string() + " " +
                                (dir / "oracle.txt").string();
        ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
        std::ifstream in(dir / "oracle.txt");
        std::vector<std::int16_t> want;
        for (int v; in >> v;) want.push_back(static_cast<std::int16_t>(v));
        ASSERT_EQ(want.size(), ours.size());
        EXPECT_EQ(ours, want) << "key " << key;
        EXPECT_GT(std::count_if(ours.begin(), ours.end(), [](std::int16_t t) { return t >= 0; }),
                  20);
    }
}

}  // namespace
}  // namespace occ::camera
