#include <gtest/gtest.h>

#include <cmath>

#include "TestUtil.hpp"
#include "occ/fusion/Voxelizer.hpp"
#include "occ/io/ClassTableIo.hpp"
#include "occ/io/Files.hpp"
#include "occ/labels/Refiner.hpp"
#include "occ/synth/SequenceWriter.hpp"

namespace occ::labels {
namespace {

namespace fs = std::filesystem;

fusion::FilteredScan Points(const std::vector<std::pair<Eigen::Vector3f, std::uint32_t>>& pts) {
    fusion::FilteredScan s;
    for (const auto& [p, l] : pts) {
        s.xyz.insert(s.xyz.end(), {p.x(), p.y(), p.z()});
        s.semantic.push_back(SemanticOf(l));
        s.instance.push_back(InstanceOf(l));
    }
    return s;
}

GridSpec Small() {
    GridSpec g;
    g.origin = {0, 0, 0};
    g.voxel_size = 1.0f;
    g.dims = {10, 4, 2};
    return g;
}

std::size_t At(const GridSpec& g, int i, int j, int k) {
    return static_cast<std::size_t>(g.Linear(i, j, k));
}

TEST(Refiner, RemovesMovingVoxelsOutsideTheCurrentInstanceBoxes) {
    const GridSpec g = Small();
    const ClassTable& classes = io::DefaultClassTable();
    VoxelFrame f;
    f.labels.assign(static_cast<std::size_t>(g.NumVoxels()), 0);
    f.invalid.assign(f.labels.size(), 0);
    for (int i = 0; i < 8; ++i) f.labels[At(g, i, 1, 0)] = 252;  // a moving car's trail along x
    f.labels[At(g, 9, 3, 0)] = 10;                               // a parked car
    f.labels[At(g, 5, 3, 1)] = 254;  // a walker's trail, no current point
    // The current scan sees the car (instance 4) at x in [6, 8).
    const fusion::FilteredScan now = Points({{{6.5f, 1.5f, 0.5f}, MakeLabel(252, 4)},
                                             {{7.5f, 1.2f, 0.5f}, MakeLabel(252, 4)},
                                             {{9.5f, 3.5f, 0.5f}, MakeLabel(10, 9)}});
    RefineConfig c;
    const RefineReport r = Refine(f, {&now}, {Eigen::Matrix4f::Identity()}, g, classes, c);
    EXPECT_EQ(r.boxes, 1);
    for (int i = 0; i < 6; ++i) EXPECT_EQ(f.labels[At(g, i, 1, 0)], 0) << i;
    EXPECT_EQ(f.labels[At(g, 6, 1, 0)], 252);
    EXPECT_EQ(f.labels[At(g, 7, 1, 0)], 252);
    EXPECT_EQ(f.labels[At(g, 9, 3, 0)], 10);  // static: never touched
    EXPECT_EQ(f.labels[At(g, 5, 3, 1)], 0);
    EXPECT_EQ(r.removed, 7);
    EXPECT_EQ(r.per_class.at(252), 6);
    EXPECT_EQ(r.per_class.at(254), 1);
    EXPECT_EQ(std::count(f.invalid.begin(), f.invalid.end(), 1), 0);
}

TEST(Refiner, MarginAndIgnoreFill) {
    const GridSpec g = Small();
    VoxelFrame f;
    f.labels.assign(static_cast<std::size_t>(g.NumVoxels()), 0);
    f.invalid.assign(f.labels.size(), 0);
    for (int i = 0; i < 8; ++i) f.labels[At(g, i, 1, 0)] = 252;
    const fusion::FilteredScan now = Points({{{6.5f, 1.5f, 0.5f}, MakeLabel(252, 4)}});
    RefineConfig c;
    c.margin = 1;
    c.fill_ignore = true;
    const RefineReport r =
        Refine(f, {&now}, {Eigen::Matrix4f::Identity()}, g, io::DefaultClassTable(), c);
    // Box [6,6] grown by one voxel: 5..7 kept.
    EXPECT_EQ(r.removed, 5);
    EXPECT_EQ(f.labels[At(g, 5, 1, 0)], 252);
    EXPECT_EQ(f.labels[At(g, 4, 1, 0)], 0);
    EXPECT_EQ(f.invalid[At(g, 4, 1, 0)], 1);  // ignored: label 0 + invalid (255 is a raw class id)
    EXPECT_EQ(f.invalid[At(g, 5, 1, 0)], 0);
}

TEST(Refiner, TheScpnetModeIsNotTheBoxRule) {
    // SCPNet's rectification needs the raw scans and has its own tests (ScpnetTest.cpp).
    const GridSpec g = Small();
    VoxelFrame f;
    f.labels.assign(static_cast<std::size_t>(g.NumVoxels()), 0);
    f.invalid.assign(f.labels.size(), 0);
    const fusion::FilteredScan none = Points({});
    EXPECT_NE(test::ErrorOf([&] {
                  Refine(f, {&none}, {Eigen::Matrix4f::Identity()}, g, io::DefaultClassTable(),
                         RefineConfig::Defaults(RefineMode::kScpnet));
              }).find("RefineScpnet"),
              std::string::npos);
    EXPECT_EQ(RefineConfig::Defaults(RefineMode::kScpnet).mask_scans, 4);
    EXPECT_TRUE(RefineConfig::Defaults(RefineMode::kScpnet).fill_ignore);
}

// On a synthetic sequence, against the generator's true object boxes.
TEST(Refiner, AgainstTheTruthOfASyntheticSequence) {
    test::TempDir root;
    const synth::Scenario sc(synth::LoadSynthPreset("tiny"), 5, 60);
    synth::WriteSyntheticSequence(root.path(), sc, {});
    const io::KittiSequence seq = io::KittiSequence::Open(root / "sequences/00");
    const ClassTable& classes = io::DefaultClassTable();
    fusion::FusionConfig fc;
    fc.grid.voxel_size = 0.4f;
    fc.grid.dims = {128, 128, 16};
    fusion::ScanStore store(seq, fc);
    std::int64_t trail = 0, removed = 0, removed_trail = 0, static_changed = 0, kept_outside = 0;
    for (const int frame : {10, 25}) {
        auto r = fusion::VoxelizeFrame(seq, store, frame, fc, classes);
        ASSERT_TRUE(r);
        const VoxelFrame before = r->voxels;
        VoxelFrame after = before;
        const auto scan = store.Get(frame);
        Refine(after, {scan.get()}, {Eigen::Matrix4f::Identity()}, fc.grid, classes,
               RefineConfig{});
        // True current boxes of moving objects, as axis-aligned boxes in the frame (M_t is one).
        std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> boxes;
        for (const synth::TruthBox& b : sc.Truth(frame)) {
            if (!b.moving) continue;
            Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = -lo;
            for (int c = 0; c < 8; ++c) {
                const Eigen::Vector3d corner((c & 1 ? 1 : -1) * b.half.x(),
                                             (c & 2 ? 1 : -1) * b.half.y(),
                                             (c & 4 ? 1 : -1) * b.half.z());
                const Eigen::Vector3d p = b.box_to_sensor * corner;
                lo = lo.cwiseMin(p);
                hi = hi.cwiseMax(p);
            }
            boxes.emplace_back(lo, hi);
        }
        // A voxel belongs to an object when it overlaps the box (grown by the range noise).
        const double grow = 0.1;
        const auto inside = [&](const VoxelIndex& v) {
            const Eigen::Vector3d c = fc.grid.Center(v).cast<double>();
            const double h = fc.grid.voxel_size / 2.0 + grow;
            for (const auto& [lo, hi] : boxes) {
                if ((c.array() + h >= lo.array()).all() && (c.array() - h <= hi.array()).all())
                    return true;
            }
            return false;
        };
        for (std::int64_t n = 0; n < fc.grid.NumVoxels(); ++n) {
            const auto u = static_cast<std::size_t>(n);
            const bool dynamic = classes.IsMoving(before.labels[u]);
            if (!dynamic) {
                static_changed += before.labels[u] != after.labels[u] ? 1 : 0;
                continue;
            }
            const bool is_trail = !inside(fc.grid.Unravel(n));
            const bool was_removed = after.labels[u] == 0;
            trail += is_trail ? 1 : 0;
            removed += was_removed ? 1 : 0;
            removed_trail += (is_trail && was_removed) ? 1 : 0;
            kept_outside += (is_trail && !was_removed) ? 1 : 0;
        }
    }
    const double precision = static_cast<double>(removed_trail) / static_cast<double>(removed);
    const double recall = static_cast<double>(removed_trail) / static_cast<double>(trail);
    std::printf(
        "trail removal on the synthetic truth: %lld trail voxels, %lld removed, precision %.3f, "
        "recall %.3f\n",
        static_cast<long long>(trail), static_cast<long long>(removed), precision, recall);
    EXPECT_EQ(static_changed, 0);  // parked cars and everything static: untouched
    EXPECT_GT(trail, 1000);
    // Every dynamic voxel outside every true current box is gone.
    EXPECT_EQ(kept_outside, 0);
    EXPECT_EQ(recall, 1.0);
    EXPECT_GT(precision, 0.8);
}

}  // namespace
}  // namespace occ::labels
