#pragma once

#include <exception>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

namespace occ {

/// The one exception type of libocc. Thrown for bad input (the message starts with the file, frame
/// or line concerned and says what is wrong) and for broken API contracts. Expected outcomes (a
/// file that may be absent, a point outside the grid) are returned as std::optional / bool instead.
class Error : public std::runtime_error {
  public:
    using std::runtime_error::runtime_error;
};

/// A command line that cannot be run as given (options missing or contradicting each other): the
/// programs exit 2 for it, as for a parse error, and 1 for every other error.
class UsageError : public Error {
  public:
    using Error::Error;
};

/// Concatenates streamable values into a string (for error messages).
template <typename... Args>
std::string Str(Args&&... args) {
    std::ostringstream out;
    (out << ... << std::forward<Args>(args));
    return out.str();
}

/// Throws occ::Error with the concatenation of args.
template <typename... Args>
[[noreturn]] void Fail(Args&&... args) {
    throw Error(Str(std::forward<Args>(args)...));
}

/// Throws occ::UsageError with the concatenation of args.
template <typename... Args>
[[noreturn]] void FailUsage(Args&&... args) {
    throw UsageError(Str(std::forward<Args>(args)...));
}

/// What a program prints for an error, on one line: the message without what a library wrapped
/// around it (LibTorch's DataLoader says "Caught exception in DataLoader worker thread. Original
/// message: ..." and may append a backtrace), and its exit status (2: usage, 1: anything else).
std::string ErrorLine(const std::exception& e);
int ExitStatusOf(const std::exception& e);
/// Prints "PROGRAM: error: LINE" to stderr and returns the exit status.
int ReportError(const char* program, const std::exception& e);

}  // namespace occ
