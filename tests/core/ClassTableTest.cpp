#include <gtest/gtest.h>

#include "TestUtil.hpp"
#include "occ/core/ClassTable.hpp"
#include "occ/core/Error.hpp"

namespace occ {
namespace {

// A minimal hand-built table: 20 train ids, raw ids 0..19 mapping to themselves, plus raw 99 -> 0
// and a moving raw 300 -> 1.
ClassTableData MinimalData() {
    ClassTableData d;
    for (int t = 0; t < ClassTable::kNumTrain; ++t) {
        RawClass c;
        c.raw = static_cast<std::uint16_t>(t);
        c.name = "c" + std::to_string(t);
        c.train = static_cast<std::uint8_t>(t);
        c.rgb = {static_cast<std::uint8_t>(t), 0, 0};
        d.raw_classes.push_back(c);
        d.train_to_raw.push_back(static_cast<std::uint16_t>(t));
        d.train_ignored.push_back(t == 0);
    }
    RawClass other{99, "other", {1, 2, 3}, 0, false};
    RawClass moving{300, "moving-c1", {4, 5, 6}, 1, true};
    d.raw_classes.push_back(other);
    d.raw_classes.push_back(moving);
    return d;
}

TEST(ClassTable, LutsFollowTheEvaluationRule) {
    const ClassTable t(MinimalData(), "test");
    EXPECT_EQ(t.EvalId(0), 0);
    EXPECT_EQ(t.EvalId(5), 5);
    EXPECT_EQ(t.EvalId(99), ClassTable::kIgnore);    // mapped to 0 but not raw 0 -> ignored
    EXPECT_EQ(t.EvalId(1234), ClassTable::kIgnore);  // unknown -> ignored
    EXPECT_EQ(t.EvalId(300), 1);
    EXPECT_EQ(t.TrainId(99), 0);
    EXPECT_EQ(t.TrainId(1234), 0);
    EXPECT_TRUE(t.IsMoving(300));
    EXPECT_FALSE(t.IsMoving(1));
    EXPECT_TRUE(t.IsKnown(99));
    EXPECT_FALSE(t.IsKnown(98));
    EXPECT_EQ(t.TrainName(0), "empty");
    EXPECT_EQ(t.TrainName(3), "c3");
    EXPECT_EQ(t.Raw(300).rgb, (Rgb{4, 5, 6}));
    EXPECT_THROW(t.Raw(98), Error);
    EXPECT_THROW(t.RawOfTrain(20), Error);
}

TEST(ClassTable, RejectsInconsistentData) {
    ClassTableData dup = MinimalData();
    dup.raw_classes.push_back(dup.raw_classes[3]);
    EXPECT_NE(test::ErrorOf([&] { ClassTable(dup, "t.yaml"); }).find("raw id 3 is listed twice"),
              std::string::npos);
    ClassTableData inv = MinimalData();
    inv.train_to_raw[4] = 5;
    EXPECT_NE(test::ErrorOf([&] { ClassTable(inv, "t.yaml"); }).find("learning_map_inv sends 4"),
              std::string::npos);
    ClassTableData range = MinimalData();
    range.raw_classes[2].train = 20;
    EXPECT_THROW(ClassTable(range, "t.yaml"), Error);
    ClassTableData short_inv = MinimalData();
    short_inv.train_to_raw.pop_back();
    EXPECT_THROW(ClassTable(short_inv, "t.yaml"), Error);
}

}  // namespace
}  // namespace occ
