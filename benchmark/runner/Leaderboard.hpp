#pragma once

// The leaderboard (docs/benchmark.md "Leaderboard"): submissions of methods (a YAML composed from
// registered parts, or a plugin) or of predictions, scored on the leaderboard's settings under a
// profile, kept as entries with their provenance and rendered as leaderboard.md and a static,
// sortable leaderboard.html beside the paper's rows and the in-tree methods.
#include <filesystem>
#include <string>
#include <vector>

namespace occ::bench {

namespace fs = std::filesystem;

struct SubmitOptions {
    std::string name;
    std::string author;
    fs::path method_yaml;       ///< a method section: {name: registered method, keys...}
    fs::path plugin;            ///< a method plugin (.so) ...
    std::string plugin_method;  ///< ... and the method it registers to train
    fs::path predictions;       ///< a folder with one submission folder per setting
    bool sandbox = false;       ///< the plugin's training under bubblewrap
    int sandbox_minutes = 60;
    bool trust = false;  ///< --yes: the submitter's code may run unsandboxed
    std::string profile;
    fs::path pack, input, results;
    int jobs = 1;
};

/// Validates, runs or scores the settings, adds the entry and renders the leaderboard. Returns
/// the process exit code.
int Submit(const SubmitOptions& options);

/// Renders RESULTS/leaderboard/{leaderboard.md, leaderboard.html} from the entries.
void RenderLeaderboard(const fs::path& results);

}  // namespace occ::bench
