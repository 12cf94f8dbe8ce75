#include <gtest/gtest.h>

#include <map>
#include <set>

#include "occ/core/ClassTable.hpp"
#include "occ/core/Error.hpp"
#include "occ/io/ClassTableIo.hpp"
#include "occ/synth/Scenario.hpp"

namespace occ::synth {
namespace {

const Scenario& Tiny() {
    static const Scenario sc(LoadSynthPreset("tiny"), 11, 30);
    return sc;
}

TEST(Scenario, SameSeedSameScanOtherSeedOther) {
    const Scenario a(LoadSynthPreset("tiny"), 3, 5);
    const Scenario b(LoadSynthPreset("tiny"), 3, 5);
    const Scenario c(LoadSynthPreset("tiny"), 4, 5);
    const SimulatedScan sa = a.Scan(2);
    const SimulatedScan sb = b.Scan(2);
    EXPECT_EQ(sa.points, sb.points);
    EXPECT_EQ(sa.labels, sb.labels);
    const SimulatedScan sc = c.Scan(2);
    EXPECT_FALSE(sa.points.rows() == sc.points.rows() && sa.points == sc.points);
}

TEST(Scenario, BinnedCastingEqualsBruteForce) {
    // The fast path (azimuth buckets) against every primitive for every ray.
    for (const int i : {0, 13, 29}) {
        const SimulatedScan fast = Tiny().Scan(i, CastMode::kBinned);
        const SimulatedScan slow = Tiny().Scan(i, CastMode::kBruteForce);
        EXPECT_EQ(fast.labels, slow.labels) << i;
        EXPECT_EQ(fast.points, slow.points) << i;
    }
}

TEST(Scenario, PointCountsPerPreset) {
    const std::int64_t tiny = Tiny().Scan(4).points.rows();
    EXPECT_GT(tiny, 1000);
    EXPECT_LT(tiny, 10000);
    const Scenario standard(LoadSynthPreset("standard"), 1, 3);
    const std::int64_t n = standard.Scan(1).points.rows();
    EXPECT_GE(n, 100000);  // the real HDL-64E gives about 100-120k per scan
    EXPECT_LE(n, 120000);
}

TEST(Scenario, NoPointInTheEgoBoxAndAllFinite) {
    for (int i = 0; i < Tiny().NumScans(); i += 3) {
        const SimulatedScan s = Tiny().Scan(i);
        for (Eigen::Index n = 0; n < s.points.rows(); ++n) {
            const float x = s.points(n, 0);
            const float y = s.points(n, 1);
            ASSERT_FALSE(x > -2.0f && x < 3.0f && std::abs(y) < 2.0f)
                << "scan " << i << " point " << n;
            ASSERT_TRUE(s.points.row(n).allFinite());
            ASSERT_GE(s.points(n, 3), 0.0f);
            ASSERT_LE(s.points(n, 3), 1.0f);
        }
    }
}

TEST(Scenario, LabelsAgreeWithTruthBoxes) {
    // A point labelled as instance k lies on object k's box at that scan, up to the range noise
    // (6 sigma: about 2e-9 of the points exceed it; 3 sigma would fail on a few of ~10^4 points).
    const double margin = 6.0 * Tiny().Config().lidar.range_noise + 1e-3;
    std::set<std::uint16_t> seen;
    for (int i = 0; i < Tiny().NumScans(); i += 2) {
        const SimulatedScan s = Tiny().Scan(i);
        std::map<std::uint16_t, TruthBox> boxes;
        for (const TruthBox& b : Tiny().Truth(i)) boxes[b.instance] = b;
        for (Eigen::Index n = 0; n < s.points.rows(); ++n) {
            const std::uint16_t inst = InstanceOf(s.labels[static_cast<std::size_t>(n)]);
            if (inst == 0) continue;
            seen.insert(inst);
            ASSERT_EQ(boxes.count(inst), 1u) << "scan " << i << " instance " << inst;
            const TruthBox& b = boxes[inst];
            const Eigen::Vector3d p = s.points.row(n).head<3>().cast<double>().transpose();
            const Eigen::Vector3d q = b.box_to_sensor.inverse() * p;
            EXPECT_TRUE(b.Contains(p, margin)) << "scan " << i << " instance " << inst << " local "
                                               << q.transpose() << " half " << b.half.transpose();
            EXPECT_EQ(SemanticOf(s.labels[static_cast<std::size_t>(n)]), b.semantic)
                << "scan " << i;
        }
    }
    EXPECT_GT(seen.size(), 5u);
}

TEST(Scenario, MovingInstancesKeepIdAndClass) {
    const ClassTable& classes = io::DefaultClassTable();
    std::map<std::uint16_t, std::set<std::uint16_t>> semantics;  // instance -> raw ids seen
    for (int i = 0; i < Tiny().NumScans(); ++i) {
        for (std::uint32_t l : Tiny().Scan(i).labels) {
            if (InstanceOf(l) != 0) semantics[InstanceOf(l)].insert(SemanticOf(l));
        }
    }
    int moving = 0;
    for (const Object& o : Tiny().GetWorld().Objects()) {
        const auto it = semantics.find(o.instance);
        if (it == semantics.end()) continue;
        for (std::uint16_t raw : it->second) {
            EXPECT_TRUE(raw == o.static_semantic || raw == o.moving_semantic) << o.instance;
            EXPECT_EQ(classes.TrainId(raw), classes.TrainId(o.static_semantic));  // same class
        }
        if (o.motion == Motion::kFollowEgo ||
            (o.motion == Motion::kConstant && o.start_time == 0.0)) {
            ++moving;
            EXPECT_EQ(it->second, std::set<std::uint16_t>{o.moving_semantic})
                << o.kind << " " << o.instance;
            EXPECT_TRUE(classes.IsMoving(o.moving_semantic));
        }
        if (o.motion == Motion::kStatic) {
            EXPECT_EQ(it->second, std::set<std::uint16_t>{o.static_semantic})
                << o.kind << " " << o.instance;
        }
    }
    EXPECT_GE(moving, 3);
}

TEST(Scenario, StartingCarSwitchesFromParkedToMovingId) {
    const Object* starter = nullptr;
    for (const Object& o : Tiny().GetWorld().Objects()) {
        if (o.motion == Motion::kConstant && o.start_time > 0.0) starter = &o;
    }
    ASSERT_NE(starter, nullptr);
    const ObjectState before = Tiny().GetWorld().StateAt(*starter, 0.0);
    const ObjectState after = Tiny().GetWorld().StateAt(*starter, starter->start_time + 0.5);
    EXPECT_FALSE(before.moving);
    EXPECT_EQ(before.semantic, 10);
    EXPECT_TRUE(after.moving);
    EXPECT_EQ(after.semantic, 252);
}

TEST(Scenario, CameraPosesRoundTripThroughTheVelodyneConversion) {
    const Eigen::Matrix4f tr = Tiny().GetCalib().Tr();
    for (int i = 0; i < Tiny().NumScans(); i += 7) {
        const Eigen::Matrix4f t = VelodynePose(Tiny().CameraPose(i).cast<float>(), tr);
        EXPECT_TRUE(t.isApprox(Tiny().PoseInFirst(i).matrix().cast<float>(), 1e-4f)) << i;
    }
    EXPECT_TRUE(Tiny().PoseInFirst(0).matrix().isIdentity(1e-12));
    // The drive turns: heading at the end differs from the start by tens of degrees.
    const Eigen::Matrix3d r = Tiny().PoseInFirst(Tiny().NumScans() - 1).linear();
    EXPECT_GT(std::abs(std::atan2(r(1, 0), r(0, 0))), 0.1);
}

TEST(Scenario, ParkedCarsStayPutInTheSequenceFrame) {
    // A static object's truth box, mapped into scan 0's frame with the poses, does not move.
    const int last = Tiny().NumScans() - 1;
    int checked = 0;
    for (const TruthBox& b0 : Tiny().Truth(0)) {
        if (b0.moving) continue;
        for (const TruthBox& b1 : Tiny().Truth(last)) {
            if (b1.instance != b0.instance || b1.moving) continue;
            const Eigen::Vector3d c0 = b0.box_to_sensor.translation();
            const Eigen::Vector3d c1 = Tiny().PoseInFirst(last) * b1.box_to_sensor.translation();
            EXPECT_NEAR((c0 - c1).norm(), 0.0, 1e-6) << b0.instance;
            ++checked;
        }
    }
    EXPECT_GT(checked, 3);
}

TEST(Scenario, TimesAreIncreasingAtTheSensorRate) {
    const auto& t = Tiny().Times();
    EXPECT_EQ(t.front(), 0.0);
    for (std::size_t i = 1; i < t.size(); ++i) {
        EXPECT_NEAR(t[i] - t[i - 1], 0.1, 1e-3);
    }
}

TEST(SynthPreset, BadPresetsAreRejected) {
    EXPECT_THROW(LoadSynthPreset("no-such-preset"), Error);
    SynthConfig c = LoadSynthPreset("tiny");
    c.lidar.dropout = 1.5;
    EXPECT_THROW(c.Validate(), Error);
}

}  // namespace
}  // namespace occ::synth
