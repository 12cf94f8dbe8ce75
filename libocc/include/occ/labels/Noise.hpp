#pragma once

#include <cstddef>
#include <cstdint>

namespace occ::labels {

/// Counts of one application of occupancy-asymmetric noise (shared/spec/protocol.md).
struct NoiseStats {
    std::int64_t occupied = 0;          ///< evaluated voxels with a class 1..19
    std::int64_t occupied_flipped = 0;  ///< of those, relabelled
    std::int64_t empty = 0;             ///< evaluated voxels with 0
    std::int64_t empty_flipped = 0;     ///< of those, relabelled to a class
    std::int64_t to_empty = 0;          ///< occupied voxels relabelled empty
    double OccupiedRate() const;        ///< realised eta (NaN without occupied voxels)
    double EmptyRate() const;           ///< realised 1e-3 eta
    void Merge(const NoiseStats& o);
};

/// The RNG algorithm recorded in pack manifests; see docs/pack-format.md for its definition.
inline constexpr const char* kNoiseRngName = "occnl-asym-splitmix64-v1";

/// Occupancy-asymmetric noise at rate `eta` on train ids (0..19, 255 = not evaluated), in place:
/// - a class y in 1..19 is replaced, with probability eta, by a uniform draw from {0..19} \ {y};
/// - 0 (empty) is replaced, with probability 1e-3 * eta, by a uniform draw from {1..19};
/// - 255 never changes.
/// Counter-based: voxel v's outcome is a pure function of (seed, sequence, frame, v, its label,
/// eta), so the result is the same whatever the threads, order, sharding or resumption.
NoiseStats ApplyAsymmetricNoise(std::uint8_t* train, std::size_t n, double eta, std::uint64_t seed,
                                int sequence, int frame);

}  // namespace occ::labels
