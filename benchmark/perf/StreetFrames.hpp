#pragma once

// Street-like full-size frames for the benchmarks, deterministic per frame number.
#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <vector>

#include "occ/core/GridSpec.hpp"
#include "occ/core/Random.hpp"

namespace occ::bench {

// A street-like frame: ground classes in bands, walls and vegetation at the sides, parked cars,
// empty air; ~40 % of the volume invalid (behind things); the prediction agrees with 75 % of the
// occupied voxels and adds some false positives near the ground.
inline void MakeStreetFrame(int frame, const occ::GridSpec& g, std::vector<std::uint16_t>& gt,
                            std::vector<std::uint8_t>& invalid, std::vector<std::uint16_t>& pred) {
    const auto n = static_cast<std::size_t>(g.NumVoxels());
    gt.assign(n, 0);
    invalid.assign(n, 0);
    pred.assign(n, 0);
    const auto seed = static_cast<std::uint64_t>(frame);
    for (int i = 0; i < g.dims[0]; ++i) {
        for (int j = 0; j < g.dims[1]; ++j) {
            const std::uint64_t h = occ::CounterHash(seed, static_cast<std::uint64_t>(i),
                                                     static_cast<std::uint64_t>(j), 0);
            const int ground = 7 + static_cast<int>(h % 2);
            const int band = std::abs(j - 128);
            const std::uint16_t ground_id = band < 20 ? 40 : band < 30 ? 48 : band < 45 ? 72 : 70;
            int top = ground;
            std::uint16_t top_id = ground_id;
            if (band >= 45 && (i / 16 + frame) % 3 == 0) {
                top = ground + 12;
                top_id = 50;  // building
            } else if (band >= 32 && band < 40 && ((i + frame) / 12) % 4 == 0) {
                top = ground + 7;
                top_id = 10;  // car
            }
            for (int k = 0; k <= std::min(top, g.dims[2] - 1); ++k) {
                const auto v = static_cast<std::size_t>(g.Linear(i, j, k));
                gt[v] = k < ground ? 0 : k == ground ? ground_id : top_id;
                if (k < ground) invalid[v] = 1;  // under the ground
            }
            // Invalid region: behind the side structures and far away.
            if (band > 50 || i > 200) {
                for (int k = 0; k < g.dims[2]; ++k)
                    invalid[static_cast<std::size_t>(g.Linear(i, j, k))] = 1;
            }
            for (int k = 0; k < g.dims[2]; ++k) {
                const auto v = static_cast<std::size_t>(g.Linear(i, j, k));
                const std::uint64_t r = occ::CounterHash(seed, static_cast<std::uint64_t>(v), 1, 2);
                if (gt[v] != 0) {
                    pred[v] = r % 4 != 0 ? gt[v] : (r % 8 == 1 ? 0 : 48);
                } else if (k == ground + 1 && r % 10 == 0) {
                    pred[v] = ground_id;
                }
            }
        }
    }
}

}  // namespace occ::bench
