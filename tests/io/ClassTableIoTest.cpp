#include <gtest/gtest.h>

#include "TestUtil.hpp"
#include "occ/io/ClassTableIo.hpp"
#include "occ/io/Files.hpp"

namespace occ::io {
namespace {

// Expected values typed from the table of shared/spec/semantickitti.md section 3 (not from our
// file).
void ExpectSemanticKittiTable(const ClassTable& t) {
    const std::vector<std::pair<int, int>> raw_to_train = {
        {0, 0},   {1, 0},   {10, 1},  {11, 2},  {13, 5},  {15, 3},  {16, 5},  {18, 4},  {20, 5},
        {30, 6},  {31, 7},  {32, 8},  {40, 9},  {44, 10}, {48, 11}, {49, 12}, {50, 13}, {51, 14},
        {52, 0},  {60, 9},  {70, 15}, {71, 16}, {72, 17}, {80, 18}, {81, 19}, {99, 0},  {252, 1},
        {253, 7}, {254, 6}, {255, 8}, {256, 5}, {257, 5}, {258, 4}, {259, 5}};
    EXPECT_EQ(t.RawClasses().size(), raw_to_train.size());
    for (const auto& [raw, train] : raw_to_train) {
        const auto r = static_cast<std::uint16_t>(raw);
        EXPECT_TRUE(t.IsKnown(r)) << raw;
        EXPECT_EQ(t.TrainId(r), train) << raw;
        const int eval = raw == 0 ? 0 : (train == 0 ? 255 : train);
        EXPECT_EQ(t.EvalId(r), eval) << raw;
        EXPECT_EQ(t.IsMoving(r), raw >= 252) << raw;
    }
    EXPECT_EQ(t.EvalId(2), 255);
    EXPECT_EQ(t.EvalId(65535), 255);
    const std::vector<int> inv = {0,  10, 11, 15, 18, 20, 30, 31, 32, 40,
                                  44, 48, 49, 50, 51, 70, 71, 72, 80, 81};
    const std::vector<Rgb> rgb = {{0, 0, 0},     {100, 150, 245}, {100, 230, 245}, {30, 60, 150},
                                  {80, 30, 180}, {0, 0, 255},     {255, 30, 30},   {255, 40, 200},
                                  {150, 30, 90}, {255, 0, 255},   {255, 150, 255}, {75, 0, 75},
                                  {175, 0, 75},  {255, 200, 0},   {255, 120, 50},  {0, 175, 0},
                                  {135, 60, 0},  {150, 240, 80},  {255, 240, 150}, {255, 0, 0}};
    for (int c = 0; c < 20; ++c) {
        EXPECT_EQ(t.RawOfTrain(c), inv[static_cast<std::size_t>(c)]) << c;
        EXPECT_EQ(t.TrainRgb(c), rgb[static_cast<std::size_t>(c)]) << c;
    }
    EXPECT_EQ(t.TrainName(0), "empty");
    EXPECT_EQ(t.TrainName(1), "car");
    EXPECT_EQ(t.TrainName(19), "traffic-sign");
    EXPECT_EQ(t.Raw(255).name, "moving-motorcyclist");
}

TEST(ClassTableIo, ShippedTableMatchesTheSpec) { ExpectSemanticKittiTable(DefaultClassTable()); }

TEST(ClassTableIo, OfficialFileLoadsTheSame) {
    // semantic-kitti-api's config/semantic-kitti.yaml, kept verbatim in tests/data (its README).
    const fs::path official =
        fs::path(OCCNL_TESTS_DIR) / "data" / "semantic-kitti-api" / "semantic-kitti.yaml";
    ASSERT_NE(ReadText(official), ReadText(fs::path(OCCNL_BUILD_DATA_DIR_FOR_TESTS) /
                                           "semantic-kitti.yaml"));  // two files, not one twice
    ExpectSemanticKittiTable(LoadClassTable(official));  // moving ids derived from the names
}

TEST(ClassTableIo, BadFiles) {
    test::TempDir dir;
    EXPECT_NE(
        test::ErrorOf([&] { LoadClassTable(dir / "none.yaml"); }).find("none.yaml: cannot open"),
        std::string::npos);
    test::WriteText(dir / "a.yaml", "labels: {0: unlabeled}\n");
    EXPECT_NE(
        test::ErrorOf([&] { LoadClassTable(dir / "a.yaml"); }).find("missing mapping 'color_map'"),
        std::string::npos);
    test::WriteText(dir / "b.yaml", "labels: [\n");
    EXPECT_NE(test::ErrorOf([&] { LoadClassTable(dir / "b.yaml"); }).find("not valid YAML"),
              std::string::npos);
    std::string text = ReadText(fs::path(OCCNL_BUILD_DATA_DIR_FOR_TESTS) / "semantic-kitti.yaml");
    const std::string from = "  10: 1     # \"car\"";
    ASSERT_NE(text.find(from), std::string::npos);
    text.replace(text.find(from), from.size(), "  10: car");
    test::WriteText(dir / "c.yaml", text);
    const std::string msg = test::ErrorOf([&] { LoadClassTable(dir / "c.yaml"); });
    EXPECT_NE(msg.find("raw id 10 learning_map: ill-typed value 'car'"), std::string::npos) << msg;
}

}  // namespace
}  // namespace occ::io
