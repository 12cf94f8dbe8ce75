#pragma once

#include <cmath>
#include <cstdint>

namespace occ {

/// SplitMix64's finaliser: a bijective, well-mixing 64-bit function.
constexpr std::uint64_t Mix64(std::uint64_t z) {
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

/// Counter-based randomness: a pure function of a seed and up to three counters (for example
/// sequence, frame, voxel), so results do not depend on threads, order or sharding.
constexpr std::uint64_t CounterHash(std::uint64_t seed, std::uint64_t a, std::uint64_t b = 0,
                                    std::uint64_t c = 0) {
    std::uint64_t h = Mix64(seed + 0x9E3779B97F4A7C15ull);
    h = Mix64(h ^ (a + 0x632BE59BD9B4E019ull));
    h = Mix64(h ^ (b + 0x8CB92BA72F3D8DD7ull));
    return Mix64(h ^ (c + 0xD6E8FEB86659FD93ull));
}

/// The top 53 bits of x as a double in [0, 1).
constexpr double UnitDouble(std::uint64_t x) {
    return static_cast<double>(x >> 11) * (1.0 / 9007199254740992.0);
}

/// A small sequential generator (SplitMix64) with its own distributions, so the same seed gives
/// the same numbers with every compiler and standard library (std:: distributions do not).
class Rng {
  public:
    explicit Rng(std::uint64_t seed) : state_(seed) {}
    std::uint64_t Next() {
        state_ += 0x9E3779B97F4A7C15ull;
        return Mix64(state_);
    }
    /// Uniform in [lo, hi).
    double Uniform(double lo = 0.0, double hi = 1.0) { return lo + (hi - lo) * UnitDouble(Next()); }
    /// Uniform integer in [lo, hi] (inclusive); hi >= lo.
    int UniformInt(int lo, int hi) {
        const auto span = static_cast<std::uint64_t>(hi - lo + 1);
        return lo + static_cast<int>(Next() % span);
    }
    bool Bernoulli(double p) { return UnitDouble(Next()) < p; }

    /// Standard normal from two independent 64-bit words (Box-Muller); for counter-based use.
    static double NormalFrom(std::uint64_t a, std::uint64_t b) {
        const double u1 = 1.0 - UnitDouble(a);  // (0, 1]
        const double u2 = UnitDouble(b);
        return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
    }

  private:
    std::uint64_t state_;
};

}  // namespace occ
