#include <gtest/gtest.h>

#include "CameraData.hpp"
#include "Config.hpp"
#include "TestUtil.hpp"
#include "occ/core/Error.hpp"
#include "occ/io/ClassTableIo.hpp"
#include "occ/io/Png.hpp"
#include "occ/pack/Builder.hpp"
#include "pack/PackFixture.hpp"

namespace occ::train {
namespace {

namespace fs = std::filesystem;

std::shared_ptr<const pack::Pack> CameraPack() {
    static test::TempDir dir;
    static const std::shared_ptr<const pack::Pack> p = [] {
        pack::BuildOptions o;
        o.variants = {"asym-50"};
        pack::BuildPack(test::PackData::Get().Root(), dir / "pack",
                        test::PackData::Get().MakeRecipe(), io::DefaultClassTable(), o);
        return std::make_shared<const pack::Pack>(pack::Pack::Open(dir / "pack"));
    }();
    return p;
}

CameraDataConfig TestCamera() {
    CameraDataConfig c;
    c.enabled = true;
    c.image.width = 320;  // the tiny preset's images are 310 x 94
    c.image.height = 96;
    return c;
}

CameraFrameSource Source() {
    return CameraFrameSource(CameraPack(), "asym-50", {"00"}, test::PackData::Get().Root(),
                             TestCamera());
}

TEST(CameraData, ASampleHoldsTheAugmentedImageItsGeometryDepthAndFlippedLabels) {
    const CameraFrameSource src = Source();
    ASSERT_GE(src.Size(), 4u);
    const std::uint64_t key = CameraKey(3, 1, 2);
    const CameraSample s = src.Load(1, true, key);
    EXPECT_EQ(s.image.sizes(), (std::vector<std::int64_t>{3, 96, 320}));
    EXPECT_EQ(s.depth.sizes(), (std::vector<std::int64_t>{6, 20}));
    EXPECT_EQ(s.labels.sizes(), (std::vector<std::int64_t>{128, 128, 16}));
    EXPECT_EQ(s.bda.sizes(), (std::vector<std::int64_t>{4, 4}));

    // The image is the warp of the photo by the key's augmentation, normalised with ImageNet's
    // mean and std.
    const auto& [seq_name, frame] = src.Frame(1);
    const fs::path png = test::PackData::Get().Root() / "sequences" / seq_name / "image_2" /
                         (io::FrameName(frame) + ".png");
    const io::RgbImage photo = io::ReadRgbPng(png);
    const camera::ImageAug aug =
        camera::SampleImageAug(TestCamera().image, photo.width, photo.height, true, key);
    const io::RgbImage warped = camera::WarpImage(photo, aug, 320, 96);
    const float mean[3] = {123.675f, 116.28f, 103.53f}, stdv[3] = {58.395f, 57.12f, 57.375f};
    for (const auto& [x, y] : {std::pair{0, 0}, {160, 50}, {319, 95}, {77, 13}}) {
        for (int ch = 0; ch < 3; ++ch) {
            EXPECT_NEAR(s.image[ch][y][x].item<float>(),
                        (warped.At(x, y)[ch] - mean[ch]) / stdv[ch], 1e-5);
        }
    }
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) EXPECT_EQ(s.post_rot[r][c].item<double>(), aug.post_rot(r, c));
    // Labels: the pack's, flipped as the BDA matrix flips the grid.
    const camera::BdaAug bda = camera::SampleBda(CameraPack()->Grid(), true, key);
    for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) EXPECT_EQ(s.bda[r][c].item<double>(), bda.matrix(r, c));
    const std::vector<std::uint8_t> want = camera::FlipVoxels(
        CameraPack()->ReadFrame("asym-50", seq_name, frame).labels, CameraPack()->Grid(), bda);
    const torch::Tensor labels = s.labels.flatten().to(torch::kUInt8).contiguous();
    EXPECT_EQ(std::vector<std::uint8_t>(labels.data_ptr<std::uint8_t>(),
                                        labels.data_ptr<std::uint8_t>() + labels.numel()),
              want);
    // Depth bins: some patches have a LiDAR point, every bin is in 0..111 or -1.
    EXPECT_GT((s.depth >= 0).sum().item<std::int64_t>(), 10);
    EXPECT_TRUE(((s.depth >= -1) & (s.depth < 112)).all().item<bool>());
}

TEST(CameraData, TheKeyFixesTheSampleAndEvaluationDoesNotAugment) {
    const CameraFrameSource src = Source();
    const CameraSample a = src.Load(0, true, CameraKey(1, 0, 5));
    const CameraSample b = src.Load(0, true, CameraKey(1, 0, 5));
    EXPECT_TRUE(torch::equal(a.image, b.image));
    EXPECT_TRUE(torch::equal(a.depth, b.depth));
    int differ = 0;
    for (std::size_t pos = 0; pos < 8; ++pos) {
        const CameraSample c = src.Load(0, true, CameraKey(1, 0, pos + 100));
        differ += torch::equal(c.post_rot, a.post_rot) ? 0 : 1;
    }
    EXPECT_GE(differ, 7);
    const CameraSample e = src.Load(0, false, 0);
    EXPECT_TRUE(torch::equal(e.bda, torch::eye(4, torch::kFloat64)));
    EXPECT_EQ(e.post_rot[0][1].item<double>(), 0.0);  // no rotation
    EXPECT_GT(e.post_rot[0][0].item<double>(), 0.0);  // no flip
    const CameraBatch batch = Collate({a, e});
    EXPECT_EQ(batch.Size(), 2);
    EXPECT_EQ(batch.labels.sizes(), (std::vector<std::int64_t>{2, 128, 128, 16}));
    EXPECT_EQ(batch.post_tran.sizes(), (std::vector<std::int64_t>{2, 3}));
}

TEST(CameraData, AMissingImageIsNamedWhenTheSourceOpens) {
    test::TempDir dir;
    const fs::path root = dir / "kitti";
    fs::copy(test::PackData::Get().Root(), root, fs::copy_options::recursive);
    const auto frames = CameraPack()->GetManifest().Variant("asym-50").frames.at("00");
    const fs::path gone =
        root / "sequences/00/image_2" / (io::FrameName(frames.at(1).frame) + ".png");
    fs::remove(gone);
    try {
        CameraFrameSource(CameraPack(), "asym-50", {"00"}, root, TestCamera());
        FAIL() << "no error";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find(io::ShortPath(gone) + ": missing"), std::string::npos)
            << e.what();
    }
}

TEST(CameraData, TheCameraSectionIsReadCheckedAndWrittenOnlyWhenEnabled) {
    const std::string base = "name: t\ndata: {train_sequences: [0], valid_sequences: [8]}\n";
    const TrainConfig plain = ParseTrainConfig(base, "plain");
    EXPECT_FALSE(plain.camera.enabled);
    EXPECT_EQ(plain.ToYaml().find("camera"), std::string::npos);  // LiDAR configs keep their text
    const TrainConfig off = ParseTrainConfig(
        base + "camera: {enabled: false, width: 640, height: 192, resize: [-0.05, 0.1]}\n", "off");
    EXPECT_EQ(off.camera.image.width, 640);
    EXPECT_DOUBLE_EQ(off.camera.image.resize_lo, -0.05);
    EXPECT_DOUBLE_EQ(off.camera.image.resize_hi, 0.1);
    const auto error = [&](const std::string& camera) {
        try {
            ParseTrainConfig(base + camera, "cfg");
        } catch (const Error& e) {
            return std::string(e.what());
        }
        return std::string();
    };
    EXPECT_NE(
        error("camera: {width: 1000}\n").find("camera.width must be a positive multiple of 16"),
        std::string::npos);
    EXPECT_NE(error("camera: {resize: [0.2, 0.1]}\n").find("camera.resize must be"),
              std::string::npos);
    EXPECT_NE(error("camera: {colour: 1}\n").find("colour"), std::string::npos);
    EXPECT_NE(error("camera: {enabled: true}\n").find("model.name lmscnet reads LiDAR voxels"),
              std::string::npos);
}

}  // namespace
}  // namespace occ::train
