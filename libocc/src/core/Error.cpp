#include "occ/core/Error.hpp"

#include <cstdio>

namespace occ {

std::string ErrorLine(const std::exception& e) {
    std::string line = e.what();
    // LibTorch's DataLoader rethrows a worker's exception inside this text; the file and the
    // problem are what the worker said.
    static const std::string kWrapped = "Original message: ";
    const auto at = line.find(kWrapped);
    if (line.rfind("Caught exception in DataLoader worker thread.", 0) == 0 &&
        at != std::string::npos)
        line = line.substr(at + kWrapped.size());
    // One line: a backtrace or a library's second line is not for the user.
    const auto eol = line.find_first_of("\r\n");
    if (eol != std::string::npos) line.resize(eol);
    while (!line.empty() && (line.back() == ' ' || line.back() == '\t')) line.pop_back();
    return line;
}

int ExitStatusOf(const std::exception& e) {
    return dynamic_cast<const UsageError*>(&e) != nullptr ? 2 : 1;
}

int ReportError(const char* program, const std::exception& e) {
    std::fprintf(stderr, "%s: error: %s\n", program, ErrorLine(e).c_str());
    return ExitStatusOf(e);
}

}  // namespace occ
