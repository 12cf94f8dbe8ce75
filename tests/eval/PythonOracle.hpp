#pragma once

// Runs Debian's python3 (numpy, PyYAML) as an independent oracle. Tests that need it skip when it
// is missing; scripts/setup.sh installs it, so CI runs them.
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "TestUtil.hpp"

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

/// Runs `script` (Python reading the file argv[1], writing the file argv[2]) on `input` lines in
/// `dir`; returns the output lines, or an empty vector when Python failed.
inline std::vector<std::string> PythonLines(const TempDir& dir, const std::string& script,
                                            const std::vector<std::string>& input) {
    {
        std::ofstream in(dir / "oracle-in.txt");
        for (const std::string& line : input) in << line << "\n";
    }
    WriteText(dir / "oracle.py", script);
    if (RunPython((dir / "oracle.py").string() + " " + (dir / "oracle-in.txt").string() + " " +
                  (dir / "oracle-out.txt").string()) != 0)
        return {};
    std::vector<std::string> out;
    std::ifstream in(dir / "oracle-out.txt");
    for (std::string line; std::getline(in, line);) out.push_back(line);
    return out;
}

/// tests/eval/official_completion.py.
inline std::string OracleScript() {
    return std::string(OCCNL_TESTS_DIR) + "/eval/official_completion.py";
}

}  // namespace occ::test
