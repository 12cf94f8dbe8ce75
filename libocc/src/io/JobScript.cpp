#include "occ/io/JobScript.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <nlohmann/json.hpp>

#include "occ/core/Error.hpp"
#include "occ/core/Version.hpp"
#include "occ/io/Files.hpp"
#include "occ/io/OutputDir.hpp"

namespace occ::io {

namespace {

const OutputKind& PlanOutput() {
    static const OutputKind kind{"an occnl plan",
                                 "plan.json",
                                 {},
                                 {"prepare.sh", "tasks.sh", "merge.sh", "prepare.sbatch",
                                  "array.sbatch", "merge.sbatch", "submit.sh", "logs"}};
    return kind;
}

bool IsJobName(const std::string& s) {
    if (s.empty()) return false;
    for (const char c : s)
        if (!(std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '-' || c == '_'))
            return false;
    return true;
}

void WriteScript(const fs::path& path, const std::string& text) {
    WriteAtomic(path, text);
    ::chmod(path.c_str(), 0755);
}

// "#SBATCH --name=value" lines of `r` (only the ones set).
std::string ResourceLines(const TaskResources& r, const std::vector<std::string>& extra) {
    std::string s;
    if (r.cpus > 0) s += Str("#SBATCH --cpus-per-task=", r.cpus, "\n");
    if (!r.memory.empty()) s += Str("#SBATCH --mem=", r.memory, "\n");
    if (!r.time.empty()) s += Str("#SBATCH --time=", r.time, "\n");
    if (r.gpus > 0) s += Str("#SBATCH --gres=gpu:", r.gpus, "\n");
    if (!r.partition.empty()) s += Str("#SBATCH --partition=", r.partition, "\n");
    for (const std::string& e : extra) s += Str("#SBATCH ", e, "\n");
    return s;
}

std::string Header(const JobPlan& plan, const std::string& role) {
    return Str("#!/bin/bash\n# ", plan.what, ": ", role, "\n# Written by ", ToolString("occnl"),
               "; docs/scale-out.md\n");
}

std::string TasksScript(const JobPlan& plan) {
    std::string s = Header(plan, Str(plan.tasks.size(), " independent tasks"));
    if (!plan.prepare.empty()) s += "# Run prepare.sh first, once.\n";
    s += "# One command per line; run them anywhere, in any order or in parallel, then merge.sh.\n"
         "# Each skips what is already done, so running a line again redoes only what is "
         "missing.\n";
    s += Str("cd ", ShellQuote(plan.workdir.string()), " || exit 1\n");
    for (const std::string& t : plan.tasks) s += t + "\n";
    return s;
}

// A one-step script (prepare.sh, merge.sh): `command` in the plan's working directory.
std::string StepScript(const JobPlan& plan, const std::string& role, const std::string& command) {
    return Header(plan, role) +
           Str("set -euo pipefail\ncd ", ShellQuote(plan.workdir.string()), "\n", command, "\n");
}

// A one-step Slurm job (prepare.sbatch, merge.sbatch) named NAME-`step`.
std::string StepBatch(const JobPlan& plan, const fs::path& dir, const std::string& step,
                      const std::string& role, const std::string& command) {
    std::string s = Header(plan, role);
    s += Str("#SBATCH --job-name=", plan.name, "-", step, "\n");
    s += ResourceLines(plan.merge_resources, plan.sbatch);
    s += Str("#SBATCH --output=", (dir / "logs" / (plan.name + "-" + step + "-%j.out")).string(),
             "\n");
    s += Str("#SBATCH --chdir=", plan.workdir.string(), "\n");
    s += Str("set -euo pipefail\ncd ", ShellQuote(plan.workdir.string()),
             "\nexport OMP_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}\n");
    return s + command + "\n";
}

std::string ArrayScript(const JobPlan& plan, const fs::path& dir) {
    const std::size_t n = plan.tasks.size();
    std::string s = Header(plan, Str("a Slurm job array of ", n, " tasks (submit.sh submits it)"));
    s += Str("#SBATCH --job-name=", plan.name, "\n#SBATCH --array=0-", n - 1, "\n");
    s += ResourceLines(plan.task, plan.sbatch);
    s += Str("#SBATCH --output=", (dir / "logs" / (plan.name + "-%A_%a.out")).string(), "\n");
    s += Str("#SBATCH --chdir=", plan.workdir.string(), "\n");
    s += Str("set -euo pipefail\ncd ", ShellQuote(plan.workdir.string()), "\ntasks=(\n");
    for (const std::string& t : plan.tasks) s += "    " + ShellQuote(t) + "\n";
    s += ")\n";
    s +=
        R"SH(id=${SLURM_ARRAY_TASK_ID:?"array.sbatch runs as a task of a Slurm job array (submit.sh)"}
count=${SLURM_ARRAY_TASK_COUNT:-${#tasks[@]}}
if (( id < 0 || id >= ${#tasks[@]} || count > ${#tasks[@]} )); then
    echo "array.sbatch: task $id of $count, but this plan has ${#tasks[@]} tasks (0..$(( ${#tasks[@]} - 1 )))" >&2
    exit 2
fi
export OMP_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}
echo "task $id ($count in this array) on $(hostname -s), job ${SLURM_JOB_ID:-?}: ${tasks[$id]}"
eval "${tasks[$id]}"
)SH";
    return s;
}

std::string SubmitScript(const JobPlan& plan) {
    std::string s = Header(plan, "submits the array, then the merge step that depends on it");
    s += R"SH(# ./submit.sh [--wait]   --wait: return when the merge step has run (its exit status),
#                         or fail at once when a task failed (the merge is then cancelled).
# Submitting again after a failure re-runs every task; each one skips what is done.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
wait=()
if [[ "${1:-}" == --wait ]]; then wait=(--wait); fi
mkdir -p "$here/logs"
)SH";
    if (plan.tasks.empty()) {
        s += R"SH(echo "no task is missing: submitting the merge step only"
merge=$(sbatch --parsable "${wait[@]}" "$here/merge.sbatch") || {
    echo "submit.sh: the merge step failed (see $here/logs)" >&2
    exit 1
}
echo "merge job ${merge%%;*} done"
)SH";
        return s;
    }
    s += Str("count=", plan.tasks.size(), "\n");
    if (!plan.prepare.empty()) {
        s += R"SH(prepare=$(sbatch --parsable "$here/prepare.sbatch")
prepare=${prepare%%;*}
echo "prepare job $prepare: runs first"
after=(--dependency=afterok:"$prepare" --kill-on-invalid-dep=yes)
)SH";
    } else {
        s += "after=()\n";
    }
    s += R"SH(array=$(sbatch --parsable "${after[@]}" "$here/array.sbatch")
array=${array%%;*}
echo "array job $array: $count tasks, logs in $here/logs"
if ((${#wait[@]} == 0)); then
    merge=$(sbatch --parsable --dependency=afterok:"$array" --kill-on-invalid-dep=yes "$here/merge.sbatch")
    echo "merge job ${merge%%;*}: runs once all $count tasks succeeded"
    exit 0
fi
if ! merge=$(sbatch --parsable --wait --dependency=afterok:"$array" --kill-on-invalid-dep=yes "$here/merge.sbatch"); then
    echo "submit.sh: a task of array job $array failed or was cancelled, so the merge did not run (see $here/logs); submit again to redo what is missing" >&2
    exit 1
fi
echo "merge job ${merge%%;*} done"
)SH";
    return s;
}

}  // namespace

Scheduler ParseScheduler(const std::string& name) {
    if (name == "slurm") return Scheduler::kSlurm;
    if (name == "shell") return Scheduler::kShell;
    Fail("--scheduler ", name, ": expected slurm or shell");
}

std::string ShellQuote(const std::string& word) {
    if (!word.empty() &&
        word.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                               "0123456789_-.,/:=+@%") == std::string::npos)
        return word;
    std::string out = "'";
    for (const char c : word) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return out + "'";
}

std::string CommandLine(const std::vector<std::string>& words) {
    std::string s;
    for (const std::string& w : words) s += (s.empty() ? "" : " ") + ShellQuote(w);
    return s;
}

fs::path SelfExecutable() {
    std::error_code ec;
    const fs::path p = fs::read_symlink("/proc/self/exe", ec);
    if (ec) Fail("/proc/self/exe: cannot find this program's path (", ec.message(), ")");
    return p;
}

namespace {

// A script is read line by line (the shell, sbatch's #SBATCH lines, a task picked by its line
// number): a newline in a path would end a comment or a directive and run the rest as a command.
void RefuseControlCharacters(const std::string& text, const std::string& what) {
    const auto bad = std::find_if(text.begin(), text.end(), [](char c) {
        return static_cast<unsigned char>(c) < 0x20 || c == 0x7f;
    });
    if (bad == text.end()) return;
    std::string shown;
    for (const char c : text.substr(0, 160)) {
        const auto u = static_cast<unsigned char>(c);
        shown += c == '\n' ? std::string("\\n")
                 : u < 0x20 || u == 0x7f
                     ? Str("\\x", "0123456789abcdef"[u >> 4], "0123456789abcdef"[u & 15])
                     : std::string(1, c);
    }
    Fail(what, " holds a newline or another control character (", shown,
         "); a job script cannot hold it on its line: rename the path");
}

}  // namespace

void WriteJobPlan(const JobPlan& plan, Scheduler scheduler, const fs::path& dir,
                  const std::vector<fs::path>& inputs, bool force) {
    if (!IsJobName(plan.name)) Fail("job name '", plan.name, "': letters, digits, - and _ only");
    RefuseControlCharacters(fs::absolute(dir).string(), "the plan directory");
    RefuseControlCharacters(plan.workdir.string(), "the working directory");
    RefuseControlCharacters(plan.what, "the plan");
    for (const std::string& t : plan.tasks) RefuseControlCharacters(t, "a task");
    RefuseControlCharacters(plan.prepare, "the prepare step");
    RefuseControlCharacters(plan.merge, "the merge step");
    StagedOutput out(dir, PlanOutput(), inputs, force);
    const fs::path final_dir = fs::absolute(dir).lexically_normal();
    out.Produce([&](const fs::path& stage) {
        WriteScript(stage / "tasks.sh", TasksScript(plan));
        if (!plan.prepare.empty())
            WriteScript(stage / "prepare.sh",
                        StepScript(plan, "the first step, before any task", plan.prepare));
        WriteScript(stage / "merge.sh",
                    StepScript(plan, "the merge step, once every task succeeded", plan.merge));
        if (scheduler == Scheduler::kSlurm) {
            MakeDirectories(stage / "logs");
            if (!plan.tasks.empty())
                WriteScript(stage / "array.sbatch", ArrayScript(plan, final_dir));
            if (!plan.prepare.empty())
                WriteScript(stage / "prepare.sbatch",
                            StepBatch(plan, final_dir, "prepare",
                                      "the first step (submit.sh makes the array wait for it)",
                                      plan.prepare));
            WriteScript(
                stage / "merge.sbatch",
                StepBatch(plan, final_dir, "merge",
                          "the merge step (submit.sh makes it wait for the array)", plan.merge));
            WriteScript(stage / "submit.sh", SubmitScript(plan));
        }
        const nlohmann::json record = {
            {"format", "occnl-plan"},
            {"version", 1},
            {"name", plan.name},
            {"what", plan.what},
            {"scheduler", scheduler == Scheduler::kSlurm ? "slurm" : "shell"},
            {"workdir", plan.workdir.string()},
            {"prepare", plan.prepare},
            {"tasks", plan.tasks},
            {"merge", plan.merge},
            {"tool", ToolString("occnl")}};
        WriteAtomic(stage / "plan.json", record.dump(1) + "\n");
    });
}

}  // namespace occ::io
