#include "methods/dpr_occ/KSchedule.hpp"

#include <algorithm>
#include <cmath>

#include "occ/core/Random.hpp"

namespace occ::train::dpr {

int CandidateK(const DprOccOptions& o, int epoch, std::uint64_t seed) {
    int k = o.k_fixed;
    if (o.k_schedule == "linear") {
        // gamma may be a fraction (a profile's epoch_scale divides it): K drops by the whole
        // part of gamma x (robust epochs before this one), the integer rule when gamma is an
        // integer.
        const double drop = std::floor(o.gamma * (epoch - o.warmup_epochs - 1) + 1e-9);
        k = static_cast<int>(std::max<double>(o.k_end, o.k_start - drop));
    } else if (o.k_schedule == "random") {
        // Counter-based: the same K for an epoch whatever the resumption ("kdrw").
        const std::uint64_t h = CounterHash(seed, static_cast<std::uint64_t>(epoch), 0x6b647277);
        k = o.k_end + static_cast<int>(h % static_cast<std::uint64_t>(o.k_start - o.k_end + 1));
    }
    return std::clamp(k, 1, 20);
}

}  // namespace occ::train::dpr
