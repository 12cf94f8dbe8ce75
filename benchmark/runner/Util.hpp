#pragma once

// Small helpers the runner's modules share.
#include <string>

namespace occ::bench {

/// The current time in UTC, ISO 8601 ("2026-12-15T08:43:45Z").
std::string UtcNow();
/// SHA-256 of `text`, 64 hex digits.
std::string HashText(const std::string& text);
/// A percentage or score with two decimals ("12.34"; "n/a" for NaN and infinities).
std::string Fixed2(double v);

}  // namespace occ::bench
