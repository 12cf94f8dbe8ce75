#pragma once

// Job scripts for a cluster scheduler (docs/scale-out.md): a list of independent tasks (one per
// pack shard, one per missing table row) and a merge step that runs once every task succeeded.
// For Slurm: a job array (array.sbatch, one task per array index), the merge as a job that depends
// on it (merge.sbatch, --dependency=afterok, cancelled when a task fails) and submit.sh, which
// submits both. For any other scheduler: the same tasks as plain command lines (tasks.sh) and
// merge.sh. Every task is idempotent (its command skips what is done), so re-submitting after a
// failure redoes only what is missing.
#include <filesystem>
#include <string>
#include <vector>

namespace occ::io {

namespace fs = std::filesystem;

enum class Scheduler { kSlurm, kShell };

/// "slurm" | "shell"; throws occ::Error otherwise.
Scheduler ParseScheduler(const std::string& name);

/// What one task asks of the scheduler. Empty strings and zeros are left to the cluster's
/// defaults.
struct TaskResources {
    int cpus = 1;           ///< --cpus-per-task
    std::string memory;     ///< --mem, e.g. "4G"
    std::string time;       ///< --time, e.g. "02:00:00"
    int gpus = 0;           ///< --gres=gpu:N
    std::string partition;  ///< --partition
};

/// A plan: the tasks and the merge step, as shell command lines.
struct JobPlan {
    std::string name;                 ///< the job name ("occnl-pack"), letters, digits, - and _
    std::string what;                 ///< one line for the scripts' header
    fs::path workdir;                 ///< where the commands run (absolute)
    std::string prepare;              ///< a command line before every task (empty: none)
    std::vector<std::string> tasks;   ///< one command line per task
    std::string merge;                ///< the command line once every task succeeded
    TaskResources task;               ///< per task
    TaskResources merge_resources;    ///< for the merge step
    std::vector<std::string> sbatch;  ///< further sbatch options for both (--account=x)
};

/// A shell word: 'text' with embedded quotes escaped (unchanged when it needs no quoting).
std::string ShellQuote(const std::string& word);

/// The words joined as one command line, each quoted as needed.
std::string CommandLine(const std::vector<std::string>& words);

/// The running program's own path (/proc/self/exe), so that the scripts call this build.
fs::path SelfExecutable();

/// Writes the plan's scripts for `scheduler` into `dir` (all at once; an earlier plan of the same
/// command there is replaced only with `force`; `inputs` are never written). Files: plan.json (the
/// record), prepare.sh (when the plan has one), tasks.sh and merge.sh (both schedulers), and for
/// Slurm prepare.sbatch, array.sbatch, merge.sbatch, submit.sh and logs/.
void WriteJobPlan(const JobPlan& plan, Scheduler scheduler, const fs::path& dir,
                  const std::vector<fs::path>& inputs, bool force);

}  // namespace occ::io
