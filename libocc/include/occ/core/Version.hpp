#pragma once

#include <string>

namespace occ {

/// The OccNL version ("MAJOR.MINOR.PATCH").
const char* Version();
/// The git commit the library was built from (12 hex digits, "-dirty" if modified, or "unknown").
const char* GitCommit();

/// How a program of OccNL names itself in --version and in the records it writes:
/// "PROGRAM VERSION (commit COMMIT)", e.g. ToolString("occnl") = "occnl 0.1.0 (commit 6cacda0...)".
inline std::string ToolString(const std::string& program) {
    return program + " " + Version() + " (commit " + GitCommit() + ")";
}

}  // namespace occ
