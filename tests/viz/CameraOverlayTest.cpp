// occnl render --camera on synthetic data: the overlay's class colours (read back with occ::io's
// PNG reader, not OpenCV's writer) against the synthetic camera's own class buffer.
#include <gtest/gtest.h>

#include <map>

#include "TestUtil.hpp"
#include "ToolRunner.hpp"
#include "occ/io/ClassTableIo.hpp"
#include "occ/io/Png.hpp"
#include "occ/io/PointCloudIo.hpp"

namespace occ::viz {
namespace {

namespace fs = std::filesystem;
using test::RunTool;

// The share of voxel pixels whose class is the camera's at that pixel, on a preset's world.
double OverlayAgreement(const std::string& preset) {
    const test::TempDir dir;
    const std::string root = (dir / "kitti").string();
    auto r =
        RunTool("synth " + root + " --scans 3 --seed 5 --save-camera-truth --preset " + preset);
    EXPECT_EQ(r.code, 0) << r.output;
    if (r.code != 0) return 0.0;
    // One scan (and the next) fused: the voxels are surfaces the camera sees, without trails.
    r = RunTool("voxelize " + root + "/sequences/00 " + (dir / "vox").string() +
                " --frames 0:0 --future 1");
    EXPECT_EQ(r.code, 0) << r.output;
    if (r.code != 0) return 0.0;
    r = RunTool("render " + (dir / "vox").string() + " --frame 0 --camera " +
                (dir / "overlay.png").string() + " --alpha 1 --input " + root + " --sequence 00");
    EXPECT_EQ(r.code, 0) << r.output;
    if (r.code != 0) return 0.0;
    EXPECT_NE(r.output.find("camera view (1241 x 376"), std::string::npos) << r.output;

    const ClassTable& classes = io::DefaultClassTable();
    std::map<std::array<int, 3>, int> colour_to_train;
    for (int c = 1; c < ClassTable::kNumTrain; ++c) {
        const Rgb rgb = classes.TrainRgb(c);
        colour_to_train[{rgb[0], rgb[1], rgb[2]}] = c;
    }
    const io::RgbImage overlay = io::ReadRgbPng(dir / "overlay.png");
    const io::RgbImage photo = io::ReadRgbPng(root + "/sequences/00/image_2/000000.png");
    EXPECT_GE(overlay.height, photo.height);
    if (overlay.height < photo.height) return 0.0;
    const std::vector<std::uint8_t> truth_bytes =
        test::ReadRaw(root + "/sequences/00/truth/camera/000000.label");
    EXPECT_EQ(truth_bytes.size(), 1241u * 376u * 4u);
    if (truth_bytes.size() != 1241u * 376u * 4u) return 0.0;
    long shown = 0, agree = 0, photo_kept = 0, photo_pixels = 0;
    for (int y = 0; y < photo.height; ++y) {
        for (int x = 0; x < photo.width; ++x) {
            const std::uint8_t* o = overlay.At(x, y);
            const auto it = colour_to_train.find({o[0], o[1], o[2]});
            const std::size_t i = static_cast<std::size_t>(y) * 1241u + static_cast<std::size_t>(x);
            std::uint32_t label = 0;
            std::memcpy(&label, &truth_bytes[4 * i], 4);
            const std::uint8_t truth = classes.EvalLut()[SemanticOf(label)];
            if (it == colour_to_train.end()) {
                ++photo_pixels;
                photo_kept += std::equal(o, o + 3, photo.At(x, y)) ? 1 : 0;
                continue;
            }
            ++shown;
            agree += it->second == truth ? 1 : 0;
        }
    }
    EXPECT_GT(shown, 100000);
    EXPECT_EQ(photo_kept, photo_pixels);  // where no voxel shows, the photo is untouched
    std::printf("overlay (%s): %ld of %ld voxel pixels show the camera's class (%.1f %%)\n",
                preset.c_str(), agree, shown,
                100.0 * static_cast<double>(agree) / static_cast<double>(shown));
    return static_cast<double>(agree) / static_cast<double>(std::max(shown, 1L));
}

// The voxels are 0.2 m cubes around the true surfaces: their edges differ from the camera's. The
// share that agrees depends on how much edge the world has near the camera: 89.7 % on the
// dense-traffic street canyon, 83.6 % on the standard suburb, where persons stand before hedges,
// 8 cm fences and verge shrubs put more pixels on voxel edges (the disagreements are spread over
// such edges: road / terrain 2.2 %, person / vegetation 1.6 %, no class pair above that).
TEST(CameraOverlay, ClassColoursAgreeWithTheCameraClassBufferWhereVoxelsShow) {
    EXPECT_GE(OverlayAgreement("dense-traffic"), 0.85);
    EXPECT_GE(OverlayAgreement("standard"), 0.80);
}

TEST(CameraOverlay, APackNeedsTheDatasetAndAMissingImageIsNamed) {
    const test::TempDir dir;
    const std::string root = (dir / "kitti").string();
    ASSERT_EQ(RunTool("synth " + root + " --preset tiny --scans 2 --no-camera").code, 0);
    ASSERT_EQ(RunTool("voxelize " + root + "/sequences/00 " + (dir / "vox").string() +
                      " --frames 0:0 --future 1")
                  .code,
              0);
    const auto r = RunTool("render " + (dir / "vox").string() + " --frame 0 --camera " +
                           (dir / "o.png").string() + " --input " + root + " --sequence 00");
    EXPECT_NE(r.code, 0);
    EXPECT_NE(r.output.find("00/image_2: missing"), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(dir / "o.png"));
    const auto no_seq = RunTool("render " + (dir / "vox").string() + " --frame 0 --camera " +
                                (dir / "o.png").string());
    EXPECT_NE(no_seq.code, 0);
    EXPECT_NE(no_seq.output.find("give --input ROOT"), std::string::npos) << no_seq.output;
}

}  // namespace
}  // namespace occ::viz
