#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <set>

#include "TestUtil.hpp"
#include "occ/io/Files.hpp"
#include "occ/io/Png.hpp"
#include "occ/synth/Camera.hpp"
#include "occ/synth/Scenario.hpp"
#include "occ/synth/SequenceWriter.hpp"

namespace occ::synth {
namespace {

// The share of LiDAR points, among those the camera sees (nothing nearer than the point along
// its pixel's ray), whose pixel shows the point's class.
struct Agreement {
    long seen = 0, same = 0;
    double Share() const {
        return seen ? static_cast<double>(same) / static_cast<double>(seen) : 0;
    }
};

Agreement ProjectScan(const Scenario& sc, int scan) {
    const SimulatedScan s = sc.Scan(scan);
    const CameraFrame f = sc.Photograph(scan);
    const camera::Pinhole cam = sc.Camera();
    Agreement a;
    for (Eigen::Index n = 0; n < s.points.rows(); ++n) {
        const std::uint16_t raw = SemanticOf(s.labels[static_cast<std::size_t>(n)]);
        if (raw == 1) continue;  // outliers are spurious returns, on no surface
        const auto p = cam.Project(s.points.row(n).head<3>().cast<double>());
        if (!p) continue;
        const long u = std::lround(p->uv.x()), v = std::lround(p->uv.y());
        if (u < 0 || v < 0 || u >= cam.Width() || v >= cam.Height()) continue;
        const auto px = static_cast<std::size_t>(v * cam.Width() + u);
        if (f.depth[px] < p->depth - 0.3) continue;  // occluded in the camera
        ++a.seen;
        a.same += SemanticOf(f.labels[px]) == raw ? 1 : 0;
    }
    return a;
}

TEST(SyntheticCamera, LidarPointsLandOnPixelsOfTheirOwnClass) {
    const Scenario sc(LoadSynthPreset("standard"), 11, 30);
    for (const int scan : {0, 23}) {
        const Agreement a = ProjectScan(sc, scan);
        EXPECT_GT(a.seen, 10000) << scan;
        std::printf("scan %d: %ld of %ld visible points on their class (%.3f %%)\n", scan, a.same,
                    a.seen, 100.0 * a.Share());
        EXPECT_GE(a.Share(), 0.99) << "scan " << scan << ": " << a.same << " of " << a.seen;
    }
}

// On the dense-traffic street, whose first frame has several cars in view.
TEST(SyntheticCamera, ShowsSkyGroundAndThingsWithNoTwoCarsAlike) {
    const Scenario sc(LoadSynthPreset("dense-traffic"), 11, 10);
    const CameraFrame f = sc.Photograph(0);
    ASSERT_EQ(f.image.width, 1241);
    ASSERT_EQ(f.image.height, 376);
    std::map<std::uint16_t, long> classes;
    std::map<std::uint16_t, std::array<double, 4>> car_colour;  // instance -> sum rgb, count
    for (std::size_t i = 0; i < f.labels.size(); ++i) {
        ++classes[SemanticOf(f.labels[i])];
        const std::uint16_t raw = SemanticOf(f.labels[i]);
        if (raw == 10 || raw == 252) {
            auto& c = car_colour[InstanceOf(f.labels[i])];
            for (std::size_t ch = 0; ch < 3; ++ch) c[ch] += f.image.rgb[3 * i + ch];
            c[3] += 1;
        }
    }
    for (const int raw : {0, 40, 48, 50, 70})
        EXPECT_GT(classes[static_cast<std::uint16_t>(raw)], 1000) << raw;
    // The bottom row's centre is road a few metres ahead (the camera is 1.65 m up, looking level:
    // 1.65 * 718.9 / 190 = 6.2 m); the top row's centre is sky, at infinite depth.
    const std::size_t bottom = 375u * 1241u + 620u;
    EXPECT_EQ(SemanticOf(f.labels[bottom]), 40);
    EXPECT_NEAR(f.depth[bottom], 6.2, 0.6);
    EXPECT_EQ(f.labels[620], 0u);
    EXPECT_TRUE(std::isinf(f.depth[620]));
    // Cars of different instances differ in mean colour (paint and brightness vary per instance).
    std::set<std::array<int, 3>> colours;
    int cars = 0;
    for (const auto& [instance, c] : car_colour) {
        if (c[3] < 200) continue;
        ++cars;
        colours.insert({static_cast<int>(c[0] / c[3] / 8), static_cast<int>(c[1] / c[3] / 8),
                        static_cast<int>(c[2] / c[3] / 8)});
    }
    EXPECT_GE(cars, 3);
    EXPECT_EQ(static_cast<int>(colours.size()), cars);
    // Texture: the road is not one flat colour.
    std::set<int> road_tones;
    for (std::size_t i = 0; i < f.labels.size(); ++i)
        if (SemanticOf(f.labels[i]) == 40) road_tones.insert(f.image.rgb[3 * i]);
    EXPECT_GT(road_tones.size(), 30u);
}

// The camera sees the standard suburb's scenery: the verges, hedges and fences, the houses, trees
// with trunks, and the unlabelled sheds (raw 0 at a finite depth, unlike the sky).
TEST(SyntheticCamera, ShowsTheStandardSuburb) {
    const Scenario sc(LoadSynthPreset("standard"), 11, 10);
    std::map<std::uint16_t, long> classes;
    long unlabeled_things = 0;
    for (const int scan : {0, 5}) {
        const CameraFrame f = sc.Photograph(scan);
        for (std::size_t i = 0; i < f.labels.size(); ++i) {
            ++classes[SemanticOf(f.labels[i])];
            if (f.labels[i] == 0u && !std::isinf(f.depth[i])) ++unlabeled_things;
        }
    }
    for (const int raw : {10, 40, 48, 50, 51, 70, 71, 72})
        EXPECT_GT(classes[static_cast<std::uint16_t>(raw)], 1000) << raw;
    EXPECT_GT(unlabeled_things, 100);
}

TEST(SyntheticCamera, ImagesAreByteIdenticalWhateverTheThreadCount) {
    const test::TempDir dir;
    const Scenario sc(LoadSynthPreset("tiny"), 4, 6);
    for (const int threads : {1, 2}) {
        SynthWriteOptions o;
        o.sequence = threads == 1 ? "01" : "02";
        o.threads = threads;
        o.save_camera_truth = true;
        const SynthSummary s = WriteSyntheticSequence(dir.path(), sc, o);
        EXPECT_EQ(s.images, 6);
    }
    for (int i = 0; i < 6; ++i) {
        const std::string name = io::FrameName(i);
        const auto a = test::ReadRaw(dir / ("sequences/01/image_2/" + name + ".png"));
        EXPECT_FALSE(a.empty());
        EXPECT_EQ(a, test::ReadRaw(dir / ("sequences/02/image_2/" + name + ".png"))) << name;
        EXPECT_EQ(test::ReadRaw(dir / ("sequences/01/truth/camera/" + name + ".label")),
                  test::ReadRaw(dir / ("sequences/02/truth/camera/" + name + ".label")));
        const io::RgbImage img = io::ReadRgbPng(dir / ("sequences/01/image_2/" + name + ".png"));
        EXPECT_EQ(img.width, 310);
        EXPECT_EQ(img.height, 94);
        EXPECT_EQ(test::ReadRaw(dir / ("sequences/01/truth/camera/" + name + ".label")).size(),
                  310u * 94u * 4u);
    }
    const std::string yaml = io::ReadText(dir / "sequences/01/truth/scenario.yaml");
    EXPECT_NE(yaml.find("camera: {enabled: true, width: 310, height: 94"), std::string::npos);
    EXPECT_NE(yaml.find("truth: truth/camera"), std::string::npos);
}

TEST(SyntheticCamera, APresetCanSwitchTheCameraOff) {
    const test::TempDir dir;
    SynthConfig c = LoadSynthPreset("tiny");
    c.camera.enabled = false;
    const Scenario sc(c, 4, 3);
    SynthWriteOptions o;
    o.save_camera_truth = true;
    const SynthSummary s = WriteSyntheticSequence(dir.path(), sc, o);
    EXPECT_EQ(s.images, 0);
    EXPECT_FALSE(std::filesystem::exists(dir / "sequences/00/image_2"));
    EXPECT_FALSE(std::filesystem::exists(dir / "sequences/00/truth/camera"));
    EXPECT_NE(io::ReadText(dir / "sequences/00/calib.txt").find("P2:"), std::string::npos);
    EXPECT_NE(io::ReadText(dir / "sequences/00/truth/scenario.yaml").find("enabled: false"),
              std::string::npos);
}

}  // namespace
}  // namespace occ::synth
