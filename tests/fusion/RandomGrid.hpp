#pragma once

#include <array>

#include "occ/core/GridSpec.hpp"
#include "occ/core/Random.hpp"

namespace occ::test {

/// A grid for the fast-path-against-reference tests: dims uniform in [lo, hi] per axis, the given
/// voxel size, and the lower corner uniform in [-reach, 0] on every axis.
inline GridSpec RandomGrid(Rng& rng, const std::array<int, 3>& lo, const std::array<int, 3>& hi,
                           float voxel_size, double reach) {
    GridSpec g;
    for (std::size_t a = 0; a < 3; ++a) g.dims[a] = rng.UniformInt(lo[a], hi[a]);
    g.voxel_size = voxel_size;
    g.origin = {static_cast<float>(rng.Uniform(-reach, 0)),
                static_cast<float>(rng.Uniform(-reach, 0)),
                static_cast<float>(rng.Uniform(-reach, 0))};
    return g;
}

}  // namespace occ::test
