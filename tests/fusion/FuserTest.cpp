#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "RandomGrid.hpp"
#include "occ/core/Error.hpp"
#include "occ/core/Random.hpp"
#include "occ/fusion/Fuser.hpp"
#include "occ/fusion/RayCaster.hpp"
#include "occ/fusion/ScanWindow.hpp"

namespace occ::fusion {
namespace {

// A filtered scan with points at the given positions and raw ids (no filtering applied).
FilteredScan Points(const std::vector<std::pair<Eigen::Vector3f, std::uint16_t>>& pts) {
    FilteredScan s;
    for (const auto& [p, l] : pts) {
        s.xyz.insert(s.xyz.end(), {p.x(), p.y(), p.z()});
        s.semantic.push_back(l);
        s.instance.push_back(0);
    }
    return s;
}

std::uint16_t LabelAt(const FusedGrid& f, const GridSpec& g, const Eigen::Vector3f& p) {
    return f.labels[static_cast<std::size_t>(g.Linear(*g.VoxelOf(p)))];
}

TEST(Fuser, PluralityTiesGoToTheLowestRawId) {
    const GridSpec g;
    const Eigen::Vector3f a(10.05f, 0.05f, 0.05f);
    const Eigen::Vector3f b(20.05f, 0.05f, 0.05f);
    const Eigen::Vector3f c(30.05f, 0.05f, 0.05f);
    const FilteredScan s = Points({{a, 252},
                                   {a, 10},
                                   {a, 252},
                                   {a, 10},  // 2 vs 2 -> 10
                                   {b, 48},
                                   {b, 40},  // 1 vs 1 -> 40
                                   {c, 48},
                                   {c, 40},
                                   {c, 48}});  // 2 vs 1 -> 48
    const FusedGrid f = Fuse({&s}, {Eigen::Matrix4f::Identity()}, g);
    EXPECT_EQ(LabelAt(f, g, a), 10);
    EXPECT_EQ(LabelAt(f, g, b), 40);
    EXPECT_EQ(LabelAt(f, g, c), 48);
    EXPECT_EQ(f.points, 9);
    EXPECT_EQ(std::count(f.occupied.begin(), f.occupied.end(), 1), 3);
}

// Counts past the fast path's per-voxel counter (2^15 - 1) and the histogram it switches to.
TEST(Fuser, LargeCountsAndManyLabelsKeepTheExactPlurality) {
    const GridSpec g;
    const Eigen::Vector3f a(10.05f, 0.05f, 0.05f);  // 40000 x 40 then 40001 x 48 -> 48
    const Eigen::Vector3f b(20.05f, 0.05f, 0.05f);  // 70000 x 44 -> 44
    const Eigen::Vector3f c(30.05f, 0.05f, 0.05f);  // 33000 x 51, then 33000 x 50 -> tie -> 50
    const Eigen::Vector3f d(40.05f, 0.05f, 0.05f);  // labels 1..12 once, 7 once more -> 7
    std::vector<std::pair<Eigen::Vector3f, std::uint16_t>> pts;
    for (int n = 0; n < 70000; ++n) pts.emplace_back(b, 44);  // first: no histogram exists yet
    for (int n = 0; n < 40000; ++n) pts.emplace_back(a, 40);
    for (int n = 0; n < 40001; ++n) pts.emplace_back(a, 48);
    for (int n = 0; n < 33000; ++n) pts.emplace_back(c, 51);
    for (int n = 0; n < 33000; ++n) pts.emplace_back(c, 50);
    for (std::uint16_t l = 12; l >= 1; --l) pts.emplace_back(d, l);
    pts.emplace_back(d, 7);
    const FilteredScan s = Points(pts);
    const FusedGrid f = Fuse({&s}, {Eigen::Matrix4f::Identity()}, g);
    EXPECT_EQ(LabelAt(f, g, a), 48);
    EXPECT_EQ(LabelAt(f, g, b), 44);
    EXPECT_EQ(LabelAt(f, g, c), 50);
    EXPECT_EQ(LabelAt(f, g, d), 7);
    EXPECT_EQ(f.points, static_cast<std::int64_t>(pts.size()));
}

// The fast fusion against the naive transcription (a std::map histogram per voxel): random
// points clustered into few voxels of a small grid, so that most voxels are mixed, with points
// outside, on the upper faces, and not finite; random anchor transforms.
TEST(Fuser, FastFusionEqualsTheReferenceOnRandomClouds) {
    Rng rng(5);
    for (int trial = 0; trial < 20; ++trial) {
        const GridSpec g =
            test::RandomGrid(rng, {1, 1, 1}, {12, 12, 6}, trial % 2 == 0 ? 0.2f : 0.5f, 2.0);
        std::vector<FilteredScan> scans(static_cast<std::size_t>(rng.UniformInt(1, 4)));
        std::vector<Eigen::Matrix4f> transforms;
        for (FilteredScan& s : scans) {
            std::vector<std::pair<Eigen::Vector3f, std::uint16_t>> pts;
            const int n = rng.UniformInt(0, 3000);
            for (int m = 0; m < n; ++m) {
                Eigen::Vector3f p;
                for (int a = 0; a < 3; ++a) {
                    const double extent =
                        g.dims[static_cast<std::size_t>(a)] * double{g.voxel_size};
                    // Mostly inside, some outside, some exactly on the upper face.
                    const int kind = rng.UniformInt(0, 9);
                    p[a] = kind == 0   ? static_cast<float>(g.origin[a] + extent)
                           : kind == 1 ? static_cast<float>(g.origin[a] + rng.Uniform(-1, 0))
                                       : static_cast<float>(g.origin[a] + rng.Uniform(0, extent));
                }
                if (rng.UniformInt(0, 200) == 0) p.x() = std::numeric_limits<float>::quiet_NaN();
                const std::uint16_t labels[] = {0, 10, 40, 44, 48, 252, 65535};
                pts.emplace_back(p, labels[rng.UniformInt(0, 6)]);
            }
            s = Points(pts);
            Eigen::Matrix4f t = Eigen::Matrix4f::Identity();
            if (rng.Bernoulli(0.5)) {
                const float yaw = static_cast<float>(rng.Uniform(-0.05, 0.05));
                t(0, 0) = std::cos(yaw);
                t(0, 1) = -std::sin(yaw);
                t(1, 0) = std::sin(yaw);
                t(1, 1) = std::cos(yaw);
                t(0, 3) = static_cast<float>(rng.Uniform(-0.3, 0.3));
            }
            transforms.push_back(t);
        }
        std::vector<const FilteredScan*> ptrs;
        for (const FilteredScan& s : scans) ptrs.push_back(&s);
        const FusedGrid fast = Fuse(ptrs, transforms, g);
        const FusedGrid ref = reference::FuseOfficial(ptrs, transforms, g);
        ASSERT_EQ(fast.labels, ref.labels) << "trial " << trial;
        ASSERT_EQ(fast.occupied, ref.occupied) << "trial " << trial;
        ASSERT_EQ(fast.points, ref.points) << "trial " << trial;
    }
}

TEST(Fuser, LabelZeroPluralityIsEmptyButStillOccludes) {
    // Two unlabelled points against one road point: the voxel is written 0 but is occupied, so it
    // still hides the voxel behind it from the sensor.
    GridSpec g;
    g.origin = {0.0f, -0.5f, -0.5f};
    g.voxel_size = 1.0f;
    g.dims = {5, 1, 1};
    const Eigen::Vector3f p(2.5f, 0.0f, 0.0f);
    const FilteredScan s = Points({{p, 0}, {p, 0}, {p, 40}});
    const FusedGrid f = Fuse({&s}, {Eigen::Matrix4f::Identity()}, g);
    EXPECT_EQ(f.labels[2], 0);
    EXPECT_EQ(f.occupied[2], 1);
    const Masks m = ComputeMasks(f.occupied, g, {}, MaskMode::kOfficial);
    EXPECT_EQ(m.occluded, (std::vector<std::uint8_t>{0, 0, 1, 1, 1}));
}

TEST(Fuser, PointsOutsideTheGridAndOnUpperFacesAreDropped) {
    const GridSpec g;
    const FilteredScan s = Points({{{51.2f, 0, 0}, 40},
                                   {{-0.01f, 0, 0}, 40},
                                   {{1, 25.6f, 0}, 40},
                                   {{1, 0, 4.4f}, 40},
                                   {{51.1f, 25.5f, 4.3f}, 40}});
    const FusedGrid f = Fuse({&s}, {Eigen::Matrix4f::Identity()}, g);
    EXPECT_EQ(f.points, 1);
    EXPECT_EQ(f.labels[static_cast<std::size_t>(g.Linear(255, 255, 31))], 40);
}

TEST(Fuser, TransformsIntoTheAnchorFrame) {
    // Scan t sits 5 m ahead of the anchor: its point at x = 1 lands at x = 6 in the anchor frame.
    Eigen::Matrix4f anchor = Eigen::Matrix4f::Identity();
    anchor(0, 3) = 100.0f;
    Eigen::Matrix4f scan = Eigen::Matrix4f::Identity();
    scan(0, 3) = 105.0f;
    const Eigen::Matrix4f ap = AnchorTransform(anchor, scan);
    EXPECT_NEAR(ap(0, 3), 5.0f, 1e-5f);
    const GridSpec g;
    const FilteredScan s = Points({{{1.05f, 0.05f, 0.05f}, 50}});
    const FusedGrid f = Fuse({&s}, {ap}, g);
    EXPECT_EQ(LabelAt(f, g, {6.05f, 0.05f, 0.05f}), 50);
}

TEST(FilterScan, RangeAndEgoBox) {
    io::LabeledScan scan;
    scan.points.resize(6, 4);
    scan.points << 2.4f, 0, 0, 0,  // closer than 2.5 m
        70.5f, 0, 0, 0,            // farther than 70 m
        2.9f, 1.9f, 0, 0,          // inside the ego box (-2 < x < 3, |y| < 2), 3.46 m away
        3.0f, 1.0f, 0, 0,          // x = 3 is outside the box
        -1.0f, 2.5f, 0.5f, 0,      // |y| >= 2
        10.0f, 0, 0, 0;            // plain
    scan.labels = {40, 40, 40, 0, 40, 0};
    const FilteredScan f = FilterScan(scan, FusionConfig{});
    EXPECT_EQ(f.Size(), 3u);
    EXPECT_EQ(f.xyz[0], 3.0f);
    EXPECT_EQ(f.xyz[3], -1.0f);
    EXPECT_EQ(f.xyz[6], 10.0f);
    EXPECT_TRUE(f.any_labelled);
    FusionConfig no_ego;
    no_ego.ego_filter = false;
    EXPECT_EQ(FilterScan(scan, no_ego).Size(), 4u);
}

TEST(ScanWindow, OfficialFutureWindowAndTheLastScan) {
    const ScanWindow w = MakeWindow(10, 100, 0, 70);
    EXPECT_EQ(w.future.front(), 11);
    EXPECT_EQ(w.future.back(), 80);
    EXPECT_EQ(w.future.size(), 70u);
    EXPECT_TRUE(w.past.empty());
    const ScanWindow clipped = MakeWindow(95, 100, 0, 70);
    EXPECT_EQ(clipped.future, (std::vector<int>{96, 97, 98, 99}));
    // The last scan of a sequence uses only itself, inserted twice.
    const ScanWindow last = MakeWindow(99, 100, 0, 70);
    EXPECT_EQ(last.future, (std::vector<int>{99}));
    EXPECT_EQ(last.LabelScans(), (std::vector<int>{99, 99}));
    EXPECT_EQ(last.OriginScans(), (std::vector<int>{99}));
    const ScanWindow moderate = MakeWindow(3, 100, 70, 70);
    EXPECT_EQ(moderate.past, (std::vector<int>{2, 1, 0}));
    EXPECT_EQ(moderate.LabelScans().size(), 1u + 70u + 3u);
    EXPECT_EQ(moderate.OriginScans().front(), 4);
    EXPECT_EQ(moderate.OriginScans().back(), 0);
}

TEST(Dilation, GrowsDynamicVoxelsIntoEmptySixNeighbours) {
    GridSpec g;
    g.dims = {5, 5, 5};
    std::vector<std::uint16_t> labels(125, 0);
    std::vector<std::uint8_t> dynamic(65536, 0);
    dynamic[252] = 1;
    dynamic[254] = 1;
    labels[static_cast<std::size_t>(g.Linear(2, 2, 2))] = 252;
    labels[static_cast<std::size_t>(g.Linear(2, 3, 2))] = 50;   // a static neighbour: kept
    labels[static_cast<std::size_t>(g.Linear(0, 0, 0))] = 254;  // at a corner: 3 neighbours
    const auto grown = DilateDynamic(labels, g, dynamic);
    EXPECT_EQ(grown.size(), 5u + 3u);
    EXPECT_EQ(labels[static_cast<std::size_t>(g.Linear(1, 2, 2))], 252);
    EXPECT_EQ(labels[static_cast<std::size_t>(g.Linear(2, 2, 3))], 252);
    EXPECT_EQ(labels[static_cast<std::size_t>(g.Linear(2, 3, 2))], 50);
    EXPECT_EQ(labels[static_cast<std::size_t>(g.Linear(1, 1, 2))], 0);  // diagonal: not 6-connected
    EXPECT_EQ(labels[static_cast<std::size_t>(g.Linear(0, 0, 1))], 254);
    // A voxel between two dynamic labels takes the most frequent, ties to the lowest raw id.
    std::vector<std::uint16_t> two(125, 0);
    two[static_cast<std::size_t>(g.Linear(1, 2, 2))] = 254;
    two[static_cast<std::size_t>(g.Linear(3, 2, 2))] = 252;
    DilateDynamic(two, g, dynamic);
    EXPECT_EQ(two[static_cast<std::size_t>(g.Linear(2, 2, 2))], 252);
}

}  // namespace
}  // namespace occ::fusion

namespace occ::fusion {
namespace {

TEST(FusionConfig, PresetsFromTheDataFile) {
    const FusionConfig mild = TrailingPreset("mild");
    EXPECT_EQ(mild.past, 0);
    EXPECT_EQ(mild.future, 70);
    EXPECT_EQ(mild.dilate, 0);
    const FusionConfig moderate = TrailingPreset("moderate");
    EXPECT_EQ(moderate.past, 70);
    EXPECT_EQ(moderate.future, 70);
    EXPECT_EQ(TrailingPreset("severe").dilate, 1);
    // The official voxelizer's settings are the defaults.
    EXPECT_EQ(mild.min_range, 2.5f);
    EXPECT_EQ(mild.max_range, 70.0f);
    EXPECT_TRUE(mild.ego_filter);
    EXPECT_EQ(mild.stride, 5);
    EXPECT_EQ(mild.grid, GridSpec::SemanticKitti());
}

TEST(FusionConfig, BadValuesAreRejected) {
    EXPECT_THROW(TrailingPreset("extreme"), Error);
    EXPECT_THROW(ParseMaskMode("exact"), Error);
    FusionConfig c;
    c.min_range = 80.0f;
    EXPECT_THROW(c.Validate(), Error);
    c = FusionConfig{};
    c.future = -1;
    EXPECT_THROW(c.Validate(), Error);
    c = FusionConfig{};
    c.stride = 0;
    EXPECT_THROW(c.Validate(), Error);
    EXPECT_THROW(MakeWindow(10, 10, 0, 70), Error);  // anchor outside the sequence
}

}  // namespace
}  // namespace occ::fusion
