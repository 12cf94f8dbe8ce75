// Asymmetric noise: realised rates within binomial bounds, uniform targets (chi-square), ignored
// voxels untouched, counter-based determinism.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "occ/core/Random.hpp"
#include "occ/labels/Noise.hpp"

namespace occ::labels {
namespace {

// A frame-sized label array: 8 % classes 1..19, 20 % ignored, the rest empty.
std::vector<std::uint8_t> Frame(std::size_t n, std::uint64_t seed) {
    std::vector<std::uint8_t> t(n, 0);
    Rng rng(seed);
    for (auto& v : t) {
        const double u = rng.Uniform(0.0, 1.0);
        if (u < 0.08)
            v = static_cast<std::uint8_t>(1 + rng.UniformInt(0, 18));
        else if (u < 0.28)
            v = 255;
    }
    return t;
}

// |x - n p| within 5 binomial standard deviations.
void ExpectBinomial(std::int64_t x, std::int64_t n, double p) {
    const double mean = static_cast<double>(n) * p;
    const double sd = std::sqrt(mean * (1.0 - p));
    EXPECT_LT(std::abs(static_cast<double>(x) - mean), 5.0 * sd + 1e-9)
        << x << " of " << n << " at p = " << p;
}

TEST(AsymmetricNoise, RealisedRatesWithinBinomialBounds) {
    const std::vector<std::uint8_t> clean = Frame(2'097'152, 1);
    for (const double eta : {0.0, 0.2, 0.5, 0.7, 0.9, 1.0}) {
        std::vector<std::uint8_t> t = clean;
        const NoiseStats s = ApplyAsymmetricNoise(t.data(), t.size(), eta, 42, 8, 0);
        EXPECT_GT(s.occupied, 100000);
        EXPECT_GT(s.empty, 1000000);
        ExpectBinomial(s.occupied_flipped, s.occupied, eta);
        ExpectBinomial(s.empty_flipped, s.empty, 1e-3 * eta);
        // What the stats say is what happened.
        std::int64_t changed_occ = 0, changed_empty = 0, to_empty = 0;
        for (std::size_t v = 0; v < t.size(); ++v) {
            if (clean[v] == 255) {
                ASSERT_EQ(t[v], 255) << "an ignored voxel changed";
                continue;
            }
            ASSERT_LT(t[v], 20);
            if (t[v] == clean[v]) continue;
            if (clean[v] == 0) {
                ++changed_empty;
                ASSERT_NE(t[v], 0);
            } else {
                ++changed_occ;
                if (t[v] == 0) ++to_empty;
            }
        }
        EXPECT_EQ(changed_occ, s.occupied_flipped);
        EXPECT_EQ(changed_empty, s.empty_flipped);
        EXPECT_EQ(to_empty, s.to_empty);
        if (eta == 0.0) {
            EXPECT_EQ(t, clean);
        }
    }
}

TEST(AsymmetricNoise, FlipTargetsAreUniform) {
    // Chi-square over the 19 possible targets of each class, and over the 19 targets of empty.
    std::vector<std::uint8_t> clean(3'000'000);
    for (std::size_t v = 0; v < clean.size(); ++v) clean[v] = static_cast<std::uint8_t>(v % 20);
    std::vector<std::uint8_t> t = clean;
    ApplyAsymmetricNoise(t.data(), t.size(), 0.9, 7, 0, 5);
    std::array<std::array<std::int64_t, 20>, 20> counts{};  // [clean][noisy]
    for (std::size_t v = 0; v < t.size(); ++v) {
        if (t[v] != clean[v]) ++counts[clean[v]][t[v]];
    }
    // 18 degrees of freedom: P(chi2 > 42.31) = 0.001.
    for (std::size_t y = 0; y < 20; ++y) {
        std::int64_t total = 0;
        for (std::size_t c = 0; c < 20; ++c) total += counts[y][c];
        ASSERT_GT(total, 50) << y;
        EXPECT_EQ(counts[y][y], 0);
        if (y == 0) continue;  // empty: too few flips at 1e-3 eta for the test; checked below
        const double expected = static_cast<double>(total) / 19.0;
        double chi2 = 0;
        for (std::size_t c = 0; c < 20; ++c) {
            if (c == y) continue;
            const double d = static_cast<double>(counts[y][c]) - expected;
            chi2 += d * d / expected;
        }
        EXPECT_LT(chi2, 42.31) << "class " << y;
    }
    // Empty voxels: only classes 1..19, uniform.
    std::vector<std::uint8_t> empty(20'000'000, 0);
    ApplyAsymmetricNoise(empty.data(), empty.size(), 1.0, 3, 1, 0);
    std::array<std::int64_t, 20> e{};
    for (const std::uint8_t v : empty) ++e[v];
    EXPECT_GT(20'000'000 - e[0], 19000);
    const double expected = static_cast<double>(20'000'000 - e[0]) / 19.0;
    double chi2 = 0;
    for (int c = 1; c < 20; ++c) {
        const double d = static_cast<double>(e[static_cast<std::size_t>(c)]) - expected;
        chi2 += d * d / expected;
    }
    EXPECT_LT(chi2, 42.31);
}

TEST(AsymmetricNoise, CounterBasedDeterminism) {
    const std::vector<std::uint8_t> clean = Frame(100000, 2);
    std::vector<std::uint8_t> a = clean, b = clean, c = clean, d = clean;
    ApplyAsymmetricNoise(a.data(), a.size(), 0.5, 1, 8, 10);
    ApplyAsymmetricNoise(b.data(), b.size(), 0.5, 1, 8, 10);
    EXPECT_EQ(a, b);
    ApplyAsymmetricNoise(c.data(), c.size(), 0.5, 1, 8, 15);  // another frame
    EXPECT_NE(a, c);
    ApplyAsymmetricNoise(d.data(), d.size(), 0.5, 2, 8, 10);  // another seed
    EXPECT_NE(a, d);
    // A voxel's outcome does not depend on the rest of the frame: noise on a copy whose other
    // voxels are ignored gives the same value at every voxel kept.
    std::vector<std::uint8_t> sparse(clean.size(), 255);
    for (std::size_t v = 0; v < clean.size(); v += 3) sparse[v] = clean[v];
    ApplyAsymmetricNoise(sparse.data(), sparse.size(), 0.5, 1, 8, 10);
    for (std::size_t v = 0; v < clean.size(); v += 3) ASSERT_EQ(sparse[v], a[v]) << v;
}

// The RNG is a format (kNoiseRngName): its draws are pinned. The golden lines were computed by
// tests/pack/noise_oracle.py --draws, a numpy transcription of docs/pack-format.md's text, not by
// this code. Labels are v % 21 with 20 standing for 255. A change here is a new RNG version.
TEST(AsymmetricNoise, DrawsArePinnedToTheDocumentedRng) {
    struct Pin {
        std::uint64_t seed;
        int sequence, frame;
        double eta;
        const char* want;
    };
    const Pin pins[] = {
        {1, 0, 0, 0.5,
         "0 1 2 3 11 12 7 7 8 1 16 4 12 13 17 15 16 13 4 19 255 0 0 11 3 16 5 6 2 11 9 18 11 19 1 "
         "8 "
         "5 16 17 8 19 255"},
        {2026, 8, 17, 0.9,
         "0 10 10 2 13 11 13 17 12 4 13 1 15 4 1 6 14 13 18 1 255 0 8 9 19 8 17 19 8 8 10 3 11 11 "
         "10 "
         "9 15 3 18 10 11 255"},
    };
    for (const Pin& pin : pins) {
        std::vector<std::uint8_t> y(42);
        for (std::size_t v = 0; v < y.size(); ++v)
            y[v] = v % 21 == 20 ? std::uint8_t{255} : static_cast<std::uint8_t>(v % 21);
        ApplyAsymmetricNoise(y.data(), y.size(), pin.eta, pin.seed, pin.sequence, pin.frame);
        std::string got;
        for (const std::uint8_t v : y) got += (got.empty() ? "" : " ") + std::to_string(v);
        EXPECT_EQ(got, pin.want) << "seed " << pin.seed;
    }
    EXPECT_STREQ(kNoiseRngName, "occnl-asym-splitmix64-v1");
}

TEST(AsymmetricNoise, BadInputIsRejected) {
    std::vector<std::uint8_t> t = {0, 1, 25};
    EXPECT_THROW(ApplyAsymmetricNoise(t.data(), t.size(), 0.5, 1, 0, 0), std::exception);
    EXPECT_THROW(ApplyAsymmetricNoise(t.data(), t.size(), 1.5, 1, 0, 0), std::exception);
    EXPECT_THROW(ApplyAsymmetricNoise(t.data(), t.size(), std::nan(""), 1, 0, 0), std::exception);
}

}  // namespace
}  // namespace occ::labels
