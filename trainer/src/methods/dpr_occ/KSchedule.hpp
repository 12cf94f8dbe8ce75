#pragma once

#include <cstdint>

#include "methods/MethodConfig.hpp"

namespace occ::train::dpr {

/// K_e, the candidate-set size of epoch e (1-based) in the robust stage (e > E_w):
/// linear: max(K_end, K_start - floor(gamma (e - E_w - 1))) (paper Eq. dynamic K: 9, 7, 5, 3, 2,
/// 2, ...; gamma may be a fraction when a profile scales it);
/// fixed: k_fixed; random: a draw in [K_end, K_start], a pure function of (seed, epoch).
/// Always within [1, 20].
int CandidateK(const DprOccOptions& o, int epoch, std::uint64_t seed);

}  // namespace occ::train::dpr
