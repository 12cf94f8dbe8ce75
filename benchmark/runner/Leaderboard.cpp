#include "Leaderboard.hpp"

#include "occ/core/Error.hpp"
namespace occ::bench {
int Submit(const SubmitOptions&) { Fail("TODO"); }
}  // namespace occ::bench
