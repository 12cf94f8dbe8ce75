#include <gtest/gtest.h>

#include "RandomGrid.hpp"
#include "occ/core/Random.hpp"
#include "occ/fusion/RayCaster.hpp"

namespace occ::fusion {
namespace {

// A one-row grid along x: dims (n, 1, 1), 1 m voxels, lower corner at (x0, -0.5, -0.5), so voxel
// centres lie on the x axis at x0 + 0.5, x0 + 1.5, ...
GridSpec Row(int n, float x0) {
    GridSpec g;
    g.origin = {x0, -0.5f, -0.5f};
    g.voxel_size = 1.0f;
    g.dims = {n, 1, 1};
    return g;
}

std::vector<std::uint8_t> Occupy(const GridSpec& g, std::initializer_list<int> cells) {
    std::vector<std::uint8_t> occ(static_cast<std::size_t>(g.NumVoxels()), 0);
    for (int c : cells) occ[static_cast<std::size_t>(c)] = 1;
    return occ;
}

TEST(RayCaster, EmptyGridHidesNothing) {
    GridSpec g;
    g.dims = {16, 16, 8};
    const std::vector<std::uint8_t> occ(static_cast<std::size_t>(g.NumVoxels()), 0);
    for (const MaskMode mode : {MaskMode::kOfficial, MaskMode::kGeometric}) {
        const Masks m = ComputeMasks(occ, g, {{1, 2, 0}}, mode);
        EXPECT_EQ(std::count(m.occluded.begin(), m.occluded.end(), 1), 0);
        EXPECT_EQ(std::count(m.invalid.begin(), m.invalid.end(), 1), 0);
    }
}

TEST(RayCaster, OccluderHidesWhatIsBehindIt) {
    // Centres 0.5 .. 4.5; the sensor at x = 0 (cell 0). Cell 2 occupied: 3 and 4 lie behind it.
    const GridSpec g = Row(5, 0.0f);
    const auto occ = Occupy(g, {2});
    for (const MaskMode mode : {MaskMode::kOfficial, MaskMode::kGeometric}) {
        const Masks m = ComputeMasks(occ, g, {}, mode);
        EXPECT_EQ(m.occluded, (std::vector<std::uint8_t>{0, 0, 1, 1, 1})) << ToString(mode);
        // With no other origin, every occluded free voxel is invalid; the occupied one never is.
        EXPECT_EQ(m.invalid, (std::vector<std::uint8_t>{0, 0, 0, 1, 1})) << ToString(mode);
    }
}

TEST(RayCaster, AnotherOriginThatSeesAVoxelMakesItValid) {
    const GridSpec g = Row(5, 0.0f);
    const auto occ = Occupy(g, {2});
    // From x = 10 (beyond the grid) voxels 3 and 4 are in plain view.
    const Masks far = ComputeMasks(occ, g, {{10.0f, 0.0f, 0.0f}}, MaskMode::kOfficial);
    EXPECT_EQ(far.occluded, (std::vector<std::uint8_t>{0, 0, 1, 1, 1}));
    EXPECT_EQ(far.invalid, (std::vector<std::uint8_t>{0, 0, 0, 0, 0}));
    // From x = 0.2, next to the current origin, they stay hidden: invalid.
    const Masks near = ComputeMasks(occ, g, {{0.2f, 0.0f, 0.0f}}, MaskMode::kOfficial);
    EXPECT_EQ(near.invalid, (std::vector<std::uint8_t>{0, 0, 0, 1, 1}));
}

TEST(RayCaster, IndexZeroEnteredByANegativeStepIsNeverTested) {
    // Centres 2 .. 5, the sensor at x = 0 is outside (below) the grid. Cell 0 is occupied. The
    // official DDA stops when a -1 step reaches index 0 (its "Out" for negative steps), before
    // testing it, so nothing behind cell 0 is occluded; the geometric mode tests it.
    const GridSpec g = Row(4, 1.5f);
    const auto occ = Occupy(g, {0});
    const Masks official = ComputeMasks(occ, g, {}, MaskMode::kOfficial);
    EXPECT_EQ(official.occluded, (std::vector<std::uint8_t>{1, 0, 0, 0}));
    const Masks geometric = ComputeMasks(occ, g, {}, MaskMode::kGeometric);
    EXPECT_EQ(geometric.occluded, (std::vector<std::uint8_t>{1, 1, 1, 1}));
}

TEST(RayCaster, TheEndpointCellIsNotTested) {
    // Centres -2 .. 2; the sensor (0, 0, 0) is in cell 2, which is occupied. Rays from both sides
    // stop on entering the endpoint's cell: only the occupied cell itself is occluded.
    const GridSpec g = Row(5, -2.5f);
    const auto occ = Occupy(g, {2});
    const Masks m = ComputeMasks(occ, g, {}, MaskMode::kOfficial);
    EXPECT_EQ(m.occluded, (std::vector<std::uint8_t>{0, 0, 1, 0, 0}));
    const Masks geo = ComputeMasks(occ, g, {}, MaskMode::kGeometric);
    EXPECT_EQ(geo.occluded, (std::vector<std::uint8_t>{0, 0, 1, 0, 0}));
}

TEST(RayCaster, VisitOrderCoversEveryVoxel) {
    for (const std::array<int, 3>& dims :
         {std::array<int, 3>{256, 256, 32}, std::array<int, 3>{7, 5, 3},
          std::array<int, 3>{3, 9, 2}, std::array<int, 3>{1, 1, 1}}) {
        GridSpec g;
        g.dims = dims;
        std::vector<std::uint32_t> order = OfficialVisitOrder(g);
        std::sort(order.begin(), order.end());
        order.erase(std::unique(order.begin(), order.end()), order.end());
        ASSERT_EQ(order.size(), static_cast<std::size_t>(g.NumVoxels()));
    }
    // 256 x 256 x 32: 128 shells of one i plane and two j rows, by hand:
    // 128 * 256 * 32 + 2 * 32 * sum_{o<128} (255 - o) = 1048576 + 1568768 visits.
    GridSpec kitti;
    EXPECT_EQ(OfficialVisitOrder(kitti).size(), 2617344u);
    // Shell 0 starts with the far x plane, column by column.
    GridSpec g;
    g.dims = {4, 3, 2};
    const auto order = OfficialVisitOrder(g);
    EXPECT_EQ(order[0], g.Linear(3, 0, 0));
    EXPECT_EQ(order[1], g.Linear(3, 0, 1));
    EXPECT_EQ(order[2], g.Linear(3, 1, 0));
    EXPECT_EQ(order[6], g.Linear(0, 0, 0));  // then the j = 0 plane for i < 3
}

// The fast path against the naive transcription on random scenes: identical bits.
TEST(RayCaster, FastOfficialEqualsReferenceOnRandomScenes) {
    Rng rng(2024);
    for (int scene = 0; scene < 40; ++scene) {
        GridSpec g;
        g.dims = {rng.UniformInt(3, 28), rng.UniformInt(3, 28), rng.UniformInt(2, 10)};
        g.voxel_size = scene % 2 == 0 ? 0.2f : 0.5f;
        // The sensor inside the grid, below it, or beside it.
        const double ex = g.dims[0] * static_cast<double>(g.voxel_size);
        const double ey = g.dims[1] * static_cast<double>(g.voxel_size);
        const double ez = g.dims[2] * static_cast<double>(g.voxel_size);
        g.origin = {static_cast<float>(-rng.Uniform(0.0, ex * 1.2)),
                    static_cast<float>(-rng.Uniform(0.0, ey)),
                    static_cast<float>(-rng.Uniform(0.0, ez))};
        std::vector<std::uint8_t> occ(static_cast<std::size_t>(g.NumVoxels()));
        const double density = rng.Uniform(0.02, 0.3);
        for (auto& o : occ) o = rng.Bernoulli(density) ? 1 : 0;
        std::vector<Eigen::Vector3f> origins;
        const int n_origins = rng.UniformInt(0, 6);
        for (int o = 0; o < n_origins; ++o) {
            if (o % 3 == 2) {
                // Just below a lower face, where truncation toward zero and floor disagree.
                origins.emplace_back(
                    g.origin.x() - static_cast<float>(rng.Uniform(0.0, g.voxel_size)),
                    static_cast<float>(rng.Uniform(-1, 1)), g.origin.z() + 0.3f);
            } else {
                origins.emplace_back(static_cast<float>(rng.Uniform(-3, 8)),
                                     static_cast<float>(rng.Uniform(-3, 3)),
                                     static_cast<float>(rng.Uniform(-1, 1)));
            }
        }
        const Masks fast = ComputeMasks(occ, g, origins, MaskMode::kOfficial);
        const Masks ref = reference::ComputeMasksOfficial(occ, g, origins);
        ASSERT_EQ(fast.occluded, ref.occluded) << "scene " << scene << " " << g.Describe();
        ASSERT_EQ(fast.invalid, ref.invalid) << "scene " << scene << " " << g.Describe();
        for (std::size_t v = 0; v < occ.size(); ++v) {
            if (occ[v] != 0) {
                ASSERT_EQ(fast.occluded[v], 1);
                ASSERT_EQ(fast.invalid[v], 0);
            }
            if (fast.invalid[v] != 0) {
                ASSERT_EQ(fast.occluded[v], 1);
            }
        }
    }
}

// The fast path's stop marks, column tables and visit runs against the naive transcription on
// scenes built to hit their edges: tall columns (runs of more than 16 visits), ground slabs and
// walls (long runs that split), origins exactly on voxel centres (a zero direction component, so
// an infinite step time on that axis, or on every axis), on lower faces, and outside the grid on
// every side (rays leaving through every face), and many origins.
TEST(RayCaster, FastOfficialEqualsReferenceOnEdgeScenes) {
    Rng rng(99);
    for (int scene = 0; scene < 48; ++scene) {
        GridSpec g =
            test::RandomGrid(rng, {2, 2, 1}, {20, 20, 40}, scene % 3 == 0 ? 0.2f : 0.25f, 3.0);
        std::vector<std::uint8_t> occ(static_cast<std::size_t>(g.NumVoxels()), 0);
        const int ground = rng.UniformInt(0, g.dims[2] - 1);
        const int wall = rng.UniformInt(0, g.dims[0] - 1);
        const double density = rng.Uniform(0.0, 0.15);
        for (int i = 0; i < g.dims[0]; ++i) {
            for (int j = 0; j < g.dims[1]; ++j) {
                for (int k = 0; k < g.dims[2]; ++k) {
                    const bool slab = k == ground && rng.Bernoulli(0.9);
                    const bool facade = i == wall && k > ground && rng.Bernoulli(0.7);
                    occ[static_cast<std::size_t>(g.Linear(i, j, k))] =
                        slab || facade || rng.Bernoulli(density) ? 1 : 0;
                }
            }
        }
        // The official voxel centre, exactly: a ray from there toward a point with the same
        // coordinate has a zero direction on that axis.
        const auto centre = [&](int a, int c) {
            return static_cast<float>(g.origin[a] + static_cast<float>(c) * g.voxel_size +
                                      0.5 * g.voxel_size);
        };
        const auto dim = [&](int a) { return g.dims[static_cast<std::size_t>(a)]; };
        const auto extent = [&](int a) { return static_cast<double>(dim(a)) * g.voxel_size; };
        std::vector<Eigen::Vector3f> origins;
        const int n_origins = rng.UniformInt(1, 12);
        for (int o = 0; o < n_origins; ++o) {
            Eigen::Vector3f e;
            for (int a = 0; a < 3; ++a) {
                const int kind = rng.UniformInt(0, 4);
                if (kind == 0) {
                    e[a] = centre(a, rng.UniformInt(0, dim(a) - 1));  // on a centre
                } else if (kind == 1) {
                    e[a] = g.origin[a] + static_cast<float>(rng.UniformInt(0, dim(a))) *
                                             g.voxel_size;  // on a face
                } else if (kind == 2) {
                    e[a] = static_cast<float>(g.origin[a] - rng.Uniform(0, 2));  // below
                } else if (kind == 3) {
                    e[a] =
                        static_cast<float>(g.origin[a] + extent(a) + rng.Uniform(0, 2));  // above
                } else {
                    e[a] = static_cast<float>(g.origin[a] + rng.Uniform(0, extent(a)));  // inside
                }
            }
            origins.push_back(e);
        }
        // Pass 0 casts toward (0, 0, 0): sometimes put a voxel centre exactly there.
        if (scene % 4 == 1)
            g.origin = {-0.5f * g.voxel_size, -0.5f * g.voxel_size, -0.5f * g.voxel_size};
        const Masks fast = ComputeMasks(occ, g, origins, MaskMode::kOfficial);
        const Masks ref = reference::ComputeMasksOfficial(occ, g, origins);
        ASSERT_EQ(fast.occluded, ref.occluded) << "scene " << scene << " " << g.Describe();
        ASSERT_EQ(fast.invalid, ref.invalid) << "scene " << scene << " " << g.Describe();
    }
}

// Geometric mode against brute-force sampling of each segment (an independent computation): they
// may disagree only on rays that graze a voxel edge or corner.
TEST(RayCaster, GeometricAgreesWithSegmentSampling) {
    Rng rng(7);
    GridSpec g;
    g.dims = {20, 16, 6};
    g.voxel_size = 0.5f;
    g.origin = {-2.1f, -4.05f, -1.3f};
    std::vector<std::uint8_t> occ(static_cast<std::size_t>(g.NumVoxels()));
    for (auto& o : occ) o = rng.Bernoulli(0.08) ? 1 : 0;
    const Masks m = ComputeMasks(occ, g, {}, MaskMode::kGeometric);
    const Eigen::Vector3d end(0, 0, 0);
    const VoxelIndex end_cell = *g.VoxelOf(Eigen::Vector3f::Zero());
    int agree = 0;
    for (std::int64_t n = 0; n < g.NumVoxels(); ++n) {
        const VoxelIndex v = g.Unravel(n);
        const Eigen::Vector3d c = g.Center(v).cast<double>();
        bool blocked = false;
        for (int s = 0; s <= 4000 && !blocked; ++s) {
            const Eigen::Vector3d p = c + (end - c) * (s / 4000.0);
            const auto cell = g.VoxelOf(p.cast<float>());
            if (!cell) break;
            if (*cell == end_cell) break;
            blocked = occ[static_cast<std::size_t>(g.Linear(*cell))] != 0;
        }
        agree += (blocked ? 1 : 0) == m.occluded[static_cast<std::size_t>(n)] ? 1 : 0;
    }
    EXPECT_GE(agree, static_cast<int>(0.995 * static_cast<double>(g.NumVoxels())));
}

}  // namespace
}  // namespace occ::fusion
