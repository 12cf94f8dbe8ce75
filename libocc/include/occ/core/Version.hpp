#pragma once

namespace occ {

/// The OccNL version ("MAJOR.MINOR.PATCH").
const char* Version();
/// The git commit the library was built from (12 hex digits, "-dirty" if modified, or "unknown").
const char* GitCommit();

}  // namespace occ
