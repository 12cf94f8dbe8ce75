// The fast accumulation against hand-computed matrices and a per-voxel loop written here.
#include <gtest/gtest.h>

#include <random>

#include "occ/core/BitPack.hpp"
#include "occ/eval/Confusion.hpp"
#include "occ/io/ClassTableIo.hpp"

namespace occ::eval {
namespace {

const ClassTable& Classes() { return io::DefaultClassTable(); }

TEST(MakeTarget, LutInvalidBitsAndUnknownIds) {
    // Raw ids: 0 empty, 10 car, 1 outlier (learning_map 0 -> ignored), 252 moving-car -> car,
    // 52 other-structure (ignored), 40 road, 48 sidewalk, 81 traffic-sign, then 9 more.
    const std::vector<std::uint16_t> raw = {0, 10, 1,  252, 52, 40, 48, 81, 0,
                                            0, 0,  10, 10,  0,  0,  0,  44};
    std::vector<std::uint8_t> invalid(raw.size(), 0);
    invalid[0] = 1;   // MSB of byte 0
    invalid[7] = 1;   // LSB of byte 0
    invalid[16] = 1;  // MSB of byte 2
    const std::vector<std::uint8_t> packed = PackBits(invalid);
    ASSERT_EQ(packed[0], 0x81);
    std::vector<std::uint8_t> target(raw.size());
    const TargetCheck check =
        MakeTarget(raw.data(), packed.data(), raw.size(), EvalLut(Classes()), target.data());
    EXPECT_EQ(check.unknown_voxel, -1);
    const std::vector<std::uint8_t> want = {255, 1, 255, 1, 255, 9, 11, 255, 0,
                                            0,   0, 1,   1, 0,   0, 0,  255};
    EXPECT_EQ(target, want);

    std::vector<std::uint16_t> bad = raw;
    bad[13] = 300;
    const TargetCheck c2 =
        MakeTarget(bad.data(), packed.data(), bad.size(), EvalLut(Classes()), target.data());
    EXPECT_EQ(c2.unknown_voxel, 13);
    EXPECT_EQ(c2.unknown_value, 300);
    EXPECT_EQ(target[13], 255);  // unknown ids are not evaluated
}

TEST(MakeTarget, FastPathMatchesAPerVoxelLoopOnRandomFrames) {
    std::mt19937 rng(11);
    const std::vector<std::uint16_t> values = {0, 10, 1, 40, 48, 52, 70, 252, 300};
    const EvalLut lut(Classes());
    for (int trial = 0; trial < 20; ++trial) {
        const std::size_t n = 500 + static_cast<std::size_t>(rng() % 100);
        std::vector<std::uint16_t> raw(n, 0);
        std::vector<std::uint8_t> invalid(n, 0);
        for (std::size_t v = 0; v < n; ++v) {
            if (rng() % 6 == 0) raw[v] = values[rng() % values.size()];
            invalid[v] = rng() % 3 == 0 ? 1 : 0;
        }
        std::vector<std::uint8_t> target(n);
        const TargetCheck check =
            MakeTarget(raw.data(), PackBits(invalid).data(), n, lut, target.data());
        std::int64_t first_unknown = -1;
        for (std::size_t v = 0; v < n; ++v) {
            const bool known = Classes().IsKnown(raw[v]);
            if (!known && first_unknown < 0) first_unknown = static_cast<std::int64_t>(v);
            const std::uint8_t want = invalid[v] != 0 || !known ? 255 : Classes().EvalId(raw[v]);
            ASSERT_EQ(target[v], want) << "trial " << trial << " voxel " << v;
        }
        EXPECT_EQ(check.unknown_voxel, first_unknown);
    }
}

TEST(AccumulateRaw, HandComputedMatrix) {
    // Target (train ids / 255) and raw predictions for 21 voxels: one 16-voxel block plus a tail.
    const std::vector<std::uint8_t> target = {0, 0, 0, 1, 1, 9,  9,   255, 0,  0, 0,
                                              0, 0, 0, 0, 0, 11, 255, 0,   19, 1};
    const std::vector<std::uint16_t> pred = {0, 10, 40, 10, 0, 40, 48, 10, 0,  0,  0,
                                             0, 0,  0,  0,  0, 48, 0,  81, 81, 253};
    ConfusionMatrix conf;
    EXPECT_EQ(AccumulateRaw(pred.data(), target.data(), pred.size(), EvalLut(Classes()), conf), 0);
    // Exactly: empty-empty voxels are 0 and 8..15 -> 9 voxels.
    ConfusionMatrix exact;
    exact.Add(0, 0, 9);
    exact.Add(1, 0);
    exact.Add(9, 0);
    exact.Add(1, 1);
    exact.Add(0, 1);
    exact.Add(9, 9);
    exact.Add(11, 9);
    exact.Add(11, 11);
    exact.Add(19, 0);
    exact.Add(19, 19);
    exact.Add(7, 1);  // voxel 20: 253 moving-bicyclist -> bicyclist on car
    EXPECT_EQ(conf, exact);
    EXPECT_EQ(conf.Total(), 19u);  // 21 voxels, 2 not evaluated
}

TEST(AccumulateRaw, BrokenValuesAreWhereTheOfficialScriptWouldCrash) {
    std::vector<std::uint8_t> target(40, 0);
    target[3] = 255;
    target[21] = 255;
    std::vector<std::uint16_t> pred(40, 0);
    pred[3] = 1;     // outlier (ignored) on a voxel that is not evaluated: accepted
    pred[20] = 300;  // not a raw id: broken wherever it is (the LUT lookup fails)
    pred[21] = 400;  // likewise, on a voxel that is not evaluated
    pred[39] = 99;   // other-object (ignored) on an evaluated voxel: broken (index 255)
    ConfusionMatrix conf;
    EXPECT_EQ(AccumulateRaw(pred.data(), target.data(), pred.size(), EvalLut(Classes()), conf), 3);
    EXPECT_EQ(conf.At(0, 0), 36u);  // the other evaluated voxels are still counted
    EXPECT_EQ(conf.Total(), 36u);
}

TEST(AccumulateRaw, FastPathMatchesAPerVoxelLoopOnRandomFrames) {
    std::mt19937 rng(7);
    const std::vector<std::uint16_t> raw_values = {0,  10, 11, 40, 44,  48, 50,
                                                   70, 72, 80, 81, 252, 258};
    for (int trial = 0; trial < 20; ++trial) {
        const std::size_t n = 1000 + static_cast<std::size_t>(rng() % 300);
        std::vector<std::uint16_t> pred(n, 0);
        std::vector<std::uint8_t> target(n, 0);
        for (std::size_t v = 0; v < n; ++v) {
            // Long empty runs (the fast blocks) broken by occupied and ignored voxels.
            if (rng() % 4 == 0) pred[v] = raw_values[rng() % raw_values.size()];
            const unsigned t = rng() % 8;
            target[v] = t == 0 ? 255 : t == 1 ? static_cast<std::uint8_t>(rng() % 20) : 0;
        }
        ConfusionMatrix fast;
        ASSERT_EQ(AccumulateRaw(pred.data(), target.data(), n, EvalLut(Classes()), fast), 0);
        ConfusionMatrix slow;
        for (std::size_t v = 0; v < n; ++v) {
            if (target[v] == 255) continue;
            slow.Add(Classes().EvalId(pred[v]), target[v]);
        }
        EXPECT_EQ(fast, slow) << "trial " << trial;
    }
}

TEST(AccumulateTrain, TrainIdsDirectly) {
    std::vector<std::uint8_t> target(33, 0);
    std::vector<std::uint8_t> pred(33, 0);
    target[5] = 3;
    pred[5] = 3;
    target[32] = 255;
    pred[32] = 7;
    pred[10] = 19;
    ConfusionMatrix conf;
    EXPECT_EQ(AccumulateTrain(pred.data(), target.data(), pred.size(), conf), 0);
    EXPECT_EQ(conf.At(3, 3), 1u);
    EXPECT_EQ(conf.At(19, 0), 1u);
    EXPECT_EQ(conf.At(0, 0), 30u);
    EXPECT_EQ(conf.Total(), 32u);
    pred[4] = 20;
    ConfusionMatrix c2;
    EXPECT_EQ(AccumulateTrain(pred.data(), target.data(), pred.size(), c2), 1);
}

TEST(ConfusionMatrix, MergeIsASum) {
    ConfusionMatrix a, b;
    a.Add(1, 2, 5);
    b.Add(1, 2, 3);
    b.Add(0, 0, 1);
    a.Merge(b);
    EXPECT_EQ(a.At(1, 2), 8u);
    EXPECT_EQ(a.At(0, 0), 1u);
    EXPECT_EQ(a.Total(), 9u);
}

}  // namespace
}  // namespace occ::eval
