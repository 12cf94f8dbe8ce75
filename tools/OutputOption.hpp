#pragma once

// The output side every writing command shares: --force, and a staged output that appears all at
// once (occ::io::StagedOutput) with errors that name the output the user gave, never the staging
// directory.
#include <CLI/CLI.hpp>
#include <filesystem>
#include <string>
#include <vector>

#include "occ/core/Error.hpp"
#include "occ/io/OutputDir.hpp"

namespace occ::cli {

inline void AddForce(CLI::App* cmd, bool& force, const std::string& record) {
    cmd->add_flag("--force", force,
                  "Replace OUT when it holds earlier output of this command (its " + record +
                      "); nothing else is ever replaced");
}

/// Runs `write(dir)` into a staging directory for `out`, then commits it as `out`. On any error
/// the staging directory is removed and `out` is left as it was.
template <typename Write>
void WriteStaged(const std::filesystem::path& out, const io::OutputKind& kind,
                 const std::vector<std::filesystem::path>& inputs, bool force, Write&& write) {
    io::StagedOutput staged(out, kind, inputs, force);
    try {
        write(staged.Dir());
        staged.Commit();
    } catch (const Error& e) {
        std::string message = e.what();
        // Full paths first, then the short forms (ShortPath) that name only the last parts.
        const std::pair<std::string, std::string> names[] = {
            {staged.Dir().string(), staged.Final().string()},
            {staged.Dir().filename().string(), staged.Final().filename().string()}};
        for (const auto& [stage, final_name] : names) {
            for (auto at = message.find(stage); at != std::string::npos; at = message.find(stage))
                message.replace(at, stage.size(), final_name);
        }
        throw Error(message);
    }
}

}  // namespace occ::cli
