#include "occ/labels/Noise.hpp"

#include <cmath>
#include <limits>

#include "occ/core/ClassTable.hpp"
#include "occ/core/Error.hpp"
#include "occ/core/Random.hpp"

namespace occ::labels {

double NoiseStats::OccupiedRate() const {
    return occupied == 0 ? std::numeric_limits<double>::quiet_NaN()
                         : static_cast<double>(occupied_flipped) / static_cast<double>(occupied);
}

double NoiseStats::EmptyRate() const {
    return empty == 0 ? std::numeric_limits<double>::quiet_NaN()
                      : static_cast<double>(empty_flipped) / static_cast<double>(empty);
}

void NoiseStats::Merge(const NoiseStats& o) {
    occupied += o.occupied;
    occupied_flipped += o.occupied_flipped;
    empty += o.empty;
    empty_flipped += o.empty_flipped;
    to_empty += o.to_empty;
}

namespace {

constexpr std::uint64_t kGamma = 0x9E3779B97F4A7C15ull;   // SplitMix64's increment
constexpr std::uint64_t kChoice = 0xD1B54A32D192ED03ull;  // second word, for the new label
constexpr std::uint64_t kStream = 0x6173796D6E6F6973ull;  // "asymnois": this noise's stream

// P(flip) = threshold / 2^53 with the top 53 bits of the voxel's word compared as integers, so
// the decision has no floating point in it.
std::uint64_t Threshold(double p) {
    if (p <= 0.0) return 0;
    if (p >= 1.0) return std::uint64_t{1} << 53;
    return static_cast<std::uint64_t>(std::ldexp(p, 53));
}

// Uniform in [0, 19): the high 32 bits of r scaled by 19 (relative bias below 19 / 2^32).
std::uint8_t Of19(std::uint64_t r) { return static_cast<std::uint8_t>(((r >> 32) * 19u) >> 32); }

}  // namespace

NoiseStats ApplyAsymmetricNoise(std::uint8_t* train, std::size_t n, double eta, std::uint64_t seed,
                                int sequence, int frame) {
    if (!(eta >= 0.0 && eta <= 1.0)) Fail("noise rate ", eta, " is not in [0, 1]");
    const std::uint64_t key = CounterHash(seed, static_cast<std::uint64_t>(sequence),
                                          static_cast<std::uint64_t>(frame), kStream);
    const std::uint64_t t_occupied = Threshold(eta);
    const std::uint64_t t_empty = Threshold(1e-3 * eta);
    NoiseStats s;
    for (std::size_t v = 0; v < n; ++v) {
        const std::uint8_t y = train[v];
        if (y == ClassTable::kIgnore) continue;
        if (y >= 20) Fail("noise: voxel ", v, " has train id ", unsigned{y}, " (not 0..19 or 255)");
        const std::uint64_t r = Mix64(key + (static_cast<std::uint64_t>(v) + 1) * kGamma);
        const std::uint64_t u = r >> 11;
        if (y == 0) {
            ++s.empty;
            if (u < t_empty) {
                train[v] = static_cast<std::uint8_t>(1 + Of19(Mix64(r ^ kChoice)));
                ++s.empty_flipped;
            }
        } else {
            ++s.occupied;
            if (u < t_occupied) {
                const std::uint8_t k = Of19(Mix64(r ^ kChoice));
                train[v] = k < y ? k : static_cast<std::uint8_t>(k + 1);
                ++s.occupied_flipped;
                if (train[v] == 0) ++s.to_empty;
            }
        }
    }
    return s;
}

}  // namespace occ::labels
