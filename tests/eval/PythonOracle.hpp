#pragma once

// Runs Debian's python3 (numpy, PyYAML) as an independent oracle. Tests that need it skip when it
// is missing; scripts/setup.sh installs it, so CI runs them.
#include <cstdlib>
#include <string>

namespace occ::test {

inline bool HavePythonOracle() {
    static const bool ok =
        std::system("/usr/bin/python3 -c 'import numpy, yaml' > /dev/null 2>&1") == 0;
    return ok;
}

/// Runs /usr/bin/python3 with `args`; returns the exit status.
inline int RunPython(const std::string& args) {
    return std::system(("/usr/bin/python3 " + args).c_str());
}

/// tests/eval/official_completion.py.
inline std::string OracleScript() {
    return std::string(OCCNL_TESTS_DIR) + "/eval/official_completion.py";
}

}  // namespace occ::test
