#pragma once

// Runs the built `occnl` program (OCCNL_TOOL_PATH) for end-to-end tests of the commands.
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

namespace occ::test {

struct RunResult {
    int code = -1;
    std::string output;  // stdout and stderr together
};

/// Runs `program args` through the shell, capturing stdout and stderr and the exit status.
inline RunResult RunProgram(const std::string& program, const std::string& args) {
    RunResult r;
    const std::string cmd = program + " " + args + " 2>&1";
    FILE* pipe = ::popen(cmd.c_str(), "r");
    if (pipe == nullptr) return r;
    std::array<char, 4096> buf{};
    while (std::fgets(buf.data(), static_cast<int>(buf.size()), pipe) != nullptr)
        r.output += buf.data();
    const int status = ::pclose(pipe);
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return r;
}

/// Runs the built `occnl` with `args`.
inline RunResult RunTool(const std::string& args) { return RunProgram(OCCNL_TOOL_PATH, args); }

}  // namespace occ::test
