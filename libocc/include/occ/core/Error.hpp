#pragma once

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

}  // namespace occ
