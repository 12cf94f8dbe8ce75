#pragma once

// A results directory and the runs in it (docs/benchmark.md "Results"):
//   RESULTS/occnl-bench.json          what it holds (profile, pack); written when it is created
//   RESULTS/rows.json                 table row -> run id of its last plan (finds stale rows)
//   RESULTS/runs/<run id>/config.yaml the resolved training configuration
//   RESULTS/runs/<run id>/train/      the occnl-train run directory (checkpoints: resumable)
//   RESULTS/runs/<run id>/train.log   its output
//   RESULTS/runs/<run id>/scores.json occ::eval's report of its predictions
//   RESULTS/runs/<run id>/result.json the row's numbers and provenance (the run is done)
//   RESULTS/runs/<run id>/failed.json why it failed (exit status, the log's last lines)
// Each run is one `occnl-train` process; a run is done when result.json exists, written last and
// atomically.
#include <array>
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "Plan.hpp"
#include "Spec.hpp"

namespace occ::bench {

enum class RunState { kDone, kMissing, kPartial, kFailed, kStale };
const char* StateName(RunState s);

/// Whether an occnl-bench runner is training the run now (it holds runs/ID/.lock). Reads only.
bool RunIsTraining(const fs::path& root, const std::string& run_id);

/// The numbers of a finished run (percent) and where they came from.
struct RunResult {
    std::string run_id;
    double iou = 0.0, miou = 0.0, precision = 0.0, recall = 0.0;
    std::array<double, 20> classes{};  ///< by train id (0 = empty)
    double seconds = 0.0;              ///< wall time of the training process (all invocations)
    int epochs = 0;
    std::string variant, method, pack_id, profile, device, tool_version, tool_commit;
    int threads = 0;
    std::uint64_t seed = 1;  ///< the training seed
};

/// Opens (or, with `create`, makes) a results directory for `profile`. Refuses a directory that
/// holds files occnl-bench did not write, results of another profile, or one that lies in (or
/// holds) one of `inputs` (the pack, the dataset), before anything is written.
void OpenResults(const fs::path& root, const Profile& profile, bool create,
                 const std::vector<fs::path>& inputs);
/// The profile a results directory was made for (empty if it is none).
std::string ResultsProfile(const fs::path& root);
/// What the results directory records of its profile: name, description, data_note, file.
std::map<std::string, std::string> ResultsProfileInfo(const fs::path& root);

fs::path RunDir(const fs::path& root, const std::string& run_id);

/// RESULTS/rows.json: index key ("II/asym-50/agce/seed-2") -> run id; empty when absent.
using RowIndex = std::map<std::string, std::string>;
RowIndex LoadRowIndex(const fs::path& root);
/// The run ids a table row's plan recorded, one per seed (in seed order), or the one run of a
/// directory written before seeds ("II/asym-50/agce" itself).
std::vector<std::string> RowRunIds(const RowIndex& index, const std::string& key);
std::optional<RunResult> LoadResult(const fs::path& root, const std::string& run_id);
/// The state of a planned row in `root`: the state of its run, or stale when the run is missing
/// and the row's recorded run (rows.json) is done.
RunState StateOf(const fs::path& root, const PlannedRow& row);
/// The state of a run by its files alone: done, failed, partial or missing (never stale).
RunState StateOfRun(const fs::path& root, const std::string& run_id);

struct RunnerOptions {
    fs::path pack, input, results;
    int jobs = 1;
    bool keep_predictions = false;
    fs::path trainer;                     ///< occnl-train (empty: found beside occnl-bench)
    std::vector<std::string> train_args;  ///< extra occnl-train arguments (--plugin ...)
    bool sandbox = false;                 ///< run occnl-train under bubblewrap (untrusted code)
    int sandbox_seconds = 0;              ///< wall-time limit per run in the sandbox (0: none)
    long long sandbox_file_bytes = 0;     ///< largest file a sandboxed run may write (0: none)
    bool quiet = false;
};

/// The occnl-train program: RunnerOptions::trainer, $OCCNL_TRAIN, beside this program
/// (bin/, or ../trainer/ in a build tree), or on PATH.
fs::path FindTrainer(const fs::path& configured);

/// bubblewrap's arguments for a sandboxed command: the whole file system read-only, `dir`
/// writable, no network, its own pid and IPC namespaces, killed with its parent; and, with
/// `seconds` > 0, coreutils' timeout around the command.
std::vector<std::string> SandboxArgs(const fs::path& dir, int seconds);

struct CheckResult {
    bool ok = false;
    std::string message;  ///< what went wrong (the trainer's error line)
};

/// Loads `plugin` in occnl-train (`--list-methods`; sandboxed when options.sandbox) and checks
/// that it registers `method`.
CheckResult CheckPlugin(const fs::path& plugin, const std::string& method,
                        const RunnerOptions& options, const fs::path& scratch);

/// Runs every missing, partial or failed run of `rows` (each distinct run once), `jobs` at a
/// time, resuming partial ones from their checkpoints, scoring each with occ::eval against the
/// pack's refined valid labels, and keeps going when one fails. Prints progress and an ETA.
/// Returns the keys of the rows whose run failed.
std::vector<std::string> RunRows(const Profile& profile, const std::vector<PlannedRow>& rows,
                                 const RunnerOptions& options);

/// Scores one run's predictions (RUN/train/predictions) and writes scores.json and result.json.
RunResult ScoreRun(const fs::path& run_dir, const PlannedRow& row, const Profile& profile,
                   const fs::path& pack, double seconds, int threads);

}  // namespace occ::bench
