#include "methods/dpr_occ/KSchedule.hpp"

#include <algorithm>

#include "occ/core/Random.hpp"

namespace occ::train::dpr {

int CandidateK(const DprOccOptions& o, int epoch, std::uint64_t seed) {
    int k = o.k_fixed;
    if (o.k_schedule == "linear") {
        k = std::max(o.k_end, o.k_start - o.gamma * (epoch - o.warmup_epochs - 1));
    } else if (o.k_schedule == "random") {
        // Counter-based: the same K for an epoch whatever the resumption ("kdrw").
        const std::uint64_t h = CounterHash(seed, static_cast<std::uint64_t>(epoch), 0x6b647277);
        k = o.k_end + static_cast<int>(h % static_cast<std::uint64_t>(o.k_start - o.k_end + 1));
    }
    return std::clamp(k, 1, 20);
}

}  // namespace occ::train::dpr
