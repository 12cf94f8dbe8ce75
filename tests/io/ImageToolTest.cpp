// occnl info on image_2: presence and size, and --check decoding every voxel frame's image.
#include <gtest/gtest.h>

#include <cstdlib>

#include "TestUtil.hpp"
#include "ToolRunner.hpp"
#include "occ/io/Files.hpp"
#include "occ/io/Png.hpp"

namespace occ::test {
namespace {

struct SynthImages {
    TempDir dir;
    fs::path seq;
    explicit SynthImages(int scans) : seq(dir / "kitti/sequences/00") {
        const RunResult r = RunTool("synth " + (dir / "kitti").string() +
                                    " --preset tiny --scans " + std::to_string(scans));
        EXPECT_EQ(r.code, 0) << r.output;
    }
};

TEST(InfoImages, ReportsImagesAndTheirSizeAndChecksCleanOnes) {
    const SynthImages s(11);
    const RunResult r = RunTool("info " + s.seq.string() + " --check");
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_NE(r.output.find("image_2/      11 of 11 scans, 310 x 94 8-bit RGB"), std::string::npos)
        << r.output;
    EXPECT_NE(r.output.find("P2            focal 179.714 px"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("images        3 voxel frames' images decoded"), std::string::npos)
        << r.output;
}

TEST(InfoImages, CheckListsEveryBadImageInOneRunWithTheFileNamed) {
    const SynthImages s(21);
    const fs::path img = s.seq / "image_2";
    fs::remove(img / "000005.png");  // missing
    const TempDir hand;
    ASSERT_EQ(std::system(("/usr/bin/python3 " + std::string(OCCNL_TESTS_DIR) +
                           "/io/make_pngs.py " + hand.path().string())
                              .c_str()),
              0);
    fs::copy_file(hand / "rgb8.png", img / "000010.png", fs::copy_options::overwrite_existing);
    fs::copy_file(hand / "truncated.png", img / "000015.png", fs::copy_options::overwrite_existing);
    fs::copy_file(hand / "gray8.png", img / "000020.png", fs::copy_options::overwrite_existing);
    fs::copy_file(hand / "gray8.png", img / "000003.png", fs::copy_options::overwrite_existing);
    const RunResult plain = RunTool("info " + s.seq.string());
    EXPECT_EQ(plain.code, 0) << plain.output;  // without --check nothing is decoded
    EXPECT_NE(plain.output.find("image_2/      20 of 21 scans"), std::string::npos) << plain.output;
    const RunResult r = RunTool("info " + s.seq.string() + " --check");
    EXPECT_NE(r.code, 0) << r.output;
    EXPECT_NE(r.output.find("00/image_2: 4 bad images of 5 voxel frames"), std::string::npos)
        << r.output;
    EXPECT_NE(r.output.find("00/image_2/000005.png: missing"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("00/image_2/000010.png: 5 x 3, but the sequence's images are 310 x 94"),
              std::string::npos)
        << r.output;
    EXPECT_NE(r.output.find("00/image_2/000015.png: truncated or corrupt PNG data"),
              std::string::npos)
        << r.output;
    EXPECT_NE(r.output.find("00/image_2/000020.png: 8-bit gray PNG"), std::string::npos)
        << r.output;
    EXPECT_EQ(r.output.find("000003.png"), std::string::npos) << "not a voxel frame: " << r.output;
}

TEST(InfoImages, EachOfSemanticKittisThreeImageSizesIsValid) {
    for (const auto& [w, h] : {std::pair{1241, 376}, {1242, 375}, {1226, 370}}) {
        const SynthImages s(6);
        io::RgbImage img(w, h);
        for (std::size_t i = 0; i < img.rgb.size(); ++i)
            img.rgb[i] = static_cast<std::uint8_t>(i % 251);
        for (int f = 0; f < 6; ++f)
            io::WriteRgbPng(s.seq / "image_2" / (io::FrameName(f) + ".png"), img);
        const RunResult r = RunTool("info " + s.seq.string() + " --check");
        EXPECT_EQ(r.code, 0) << r.output;
        EXPECT_NE(r.output.find(std::to_string(w) + " x " + std::to_string(h) + " 8-bit RGB"),
                  std::string::npos)
            << r.output;
    }
}

TEST(InfoImages, ASequenceWithoutImagesSaysSo) {
    const TempDir dir;
    const RunResult w =
        RunTool("synth " + (dir / "k").string() + " --preset tiny --scans 3 --no-camera");
    ASSERT_EQ(w.code, 0) << w.output;
    const RunResult r = RunTool("info " + (dir / "k/sequences/00").string() + " --check");
    EXPECT_EQ(r.code, 0) << r.output;
    EXPECT_NE(r.output.find("image_2/      absent"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace occ::test
