// occnl-bench: the paper's tables as runnable rows, one-command reproduction, reports beside the
// paper, and the leaderboard (docs/benchmark.md). Exit codes: 0 success, 1 bad input or failed
// rows, 2 usage error.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <exception>
#include <map>
#include <set>

#include "Leaderboard.hpp"
#include "Plan.hpp"
#include "Report.hpp"
#include "Runs.hpp"
#include "Spec.hpp"
#include "occ/core/Error.hpp"
#include "occ/core/Version.hpp"
#include "occ/io/JobScript.hpp"
#include "occ/io/OutputDir.hpp"

namespace {

using namespace occ::bench;

// Seed 2 of "II/asym-90/dpr-occ" matches "II/asym-90/dpr-occ" (all its seeds),
// "II/asym-90/dpr-occ/seed-2", "II/asym-90/*" and "II/*".
bool Matches(const PlannedRow& row, const std::vector<std::string>& patterns) {
    if (patterns.empty()) return true;
    for (const std::string& p : patterns) {
        if (p == row.key || p == row.IndexKey()) return true;
        if (!p.empty() && p.back() == '*' &&
            row.IndexKey().rfind(p.substr(0, p.size() - 1), 0) == 0)
            return true;
    }
    return false;
}

std::vector<PlannedRow> Filter(std::vector<PlannedRow> rows, const std::vector<std::string>& pats) {
    std::vector<PlannedRow> out;
    for (PlannedRow& r : rows)
        if (Matches(r, pats)) out.push_back(std::move(r));
    if (out.empty()) occ::FailUsage("--rows matches no row of the selected tables");
    return out;
}

int List(const std::vector<std::string>& tables, const std::string& profile_name,
         const std::string& pack, const std::string& results,
         const std::vector<std::string>& row_patterns) {
    std::string name = profile_name;
    if (name.empty() && !results.empty()) name = ResultsProfile(results);
    if (name.empty()) occ::FailUsage("--profile is needed (or --results of an existing run)");
    const Profile profile = LoadProfile(name);
    std::string pack_id;
    if (!pack.empty()) {
        pack_id = PackId(pack);
    } else {
        occ::FailUsage("--pack is needed: the run ids depend on the pack");
    }
    const std::vector<PlannedRow> rows =
        Filter(PlanRows(profile, SelectTables(tables), pack_id), row_patterns);
    std::map<std::string, int> count;
    std::printf("profile %s, pack %s%s\n", profile.name.c_str(), pack_id.c_str(),
                results.empty() ? "" : (", results " + results).c_str());
    std::printf("%s\n", ScaledSummary(profile).c_str());
    std::printf("%-5s %-28s %-10s %-12s %-5s %-16s %s\n", "table", "row", "variant", "method",
                "seed", "run", "state");
    std::map<std::string, int> uses;
    for (const PlannedRow& r : rows) ++uses[r.run_id];
    for (const PlannedRow& r : rows) {
        std::string state = results.empty() ? "missing" : StateName(StateOf(results, r));
        // A run another runner trains now (a Slurm task, say) shows as training.
        if (!results.empty() && state != "done" && RunIsTraining(results, r.run_id))
            state = "training";
        ++count[state];
        std::printf(
            "%-5s %-28s %-10s %-12s %-5llu %-16s %s%s\n", r.table.c_str(), r.row.c_str(),
            r.variant.c_str(), r.method.c_str(), static_cast<unsigned long long>(r.seed),
            r.run_id.c_str(), state.c_str(),
            uses[r.run_id] > 1 ? occ::Str("  (shared by ", uses[r.run_id], " rows)").c_str() : "");
    }
    std::set<std::string> row_keys;
    for (const PlannedRow& r : rows) row_keys.insert(r.key);
    if (row_keys.size() == rows.size()) {
        std::printf("%zu rows, %zu distinct runs:", rows.size(), DistinctRuns(rows).size());
    } else {
        std::printf("%zu rows x seeds = %zu, %zu distinct runs:", row_keys.size(), rows.size(),
                    DistinctRuns(rows).size());
    }
    for (const auto& [s, n] : count) std::printf(" %d %s", n, s.c_str());
    std::printf("\n");
    return 0;
}

// The missing runs of the selected rows as the tasks of a job array (one run each, through
// `occnl-bench run --rows`), and the report as the merge step (docs/scale-out.md).
int Plan(const std::vector<std::string>& tables, const std::string& profile_name,
         const std::string& pack, const std::string& input, const std::string& results,
         const std::vector<std::string>& row_patterns, const std::string& scheduler_name,
         const std::string& to, const std::string& report, bool force) {
    const occ::io::Scheduler scheduler = occ::io::ParseScheduler(scheduler_name);
    const Profile profile = LoadProfile(profile_name);
    const std::vector<PlannedRow> rows =
        Filter(PlanRows(profile, SelectTables(tables), PackId(pack)), row_patterns);
    std::error_code ec;
    if (!fs::is_directory(input, ec))
        occ::Fail(input, ": not a directory (the SemanticKITTI root)");
    // A results directory of another profile or of someone else is refused before anything is
    // written; it is made (when new) only once the plan is written.
    occ::io::CheckOutsideInputs(results, {pack, input});
    if (fs::exists(results, ec) && !occ::io::IsEmptyDirectory(results))
        OpenResults(results, profile, false, {pack, input});
    const auto abs = [](const std::string& p) {
        return fs::absolute(p).lexically_normal().string();
    };
    const fs::path self = occ::io::SelfExecutable();
    std::vector<std::string> table_args = tables;
    if (table_args.empty()) table_args = {"all"};
    std::vector<std::string> common = {self.string(), "run"};
    common.insert(common.end(), table_args.begin(), table_args.end());
    for (const std::string& a :
         {std::string("--profile"), fs::absolute(profile.source).string(), std::string("--pack"),
          abs(pack), std::string("--input"), abs(input), std::string("--results"), abs(results)})
        common.push_back(a);
    // One task per distinct missing run, with every row key that shares it.
    std::vector<std::string> order;
    std::set<std::string> seen, missing;
    int done = 0;
    for (const PlannedRow& r : rows) {
        if (!seen.insert(r.run_id).second) continue;
        if (StateOf(results, r) == RunState::kDone) {
            ++done;
        } else {
            order.push_back(r.run_id);
            missing.insert(r.run_id);
        }
    }
    std::map<std::string, std::string> keys_of;
    for (const PlannedRow& r : rows) {
        if (missing.count(r.run_id) == 0) continue;
        std::string& k = keys_of[r.run_id];
        k += (k.empty() ? "" : ",") + r.IndexKey();
    }
    occ::io::JobPlan plan;
    plan.name = "occnl-bench";
    plan.what = occ::Str("profile ", profile.name, ", ", order.size(), " missing runs of ",
                         DistinctRuns(rows).size(), " into ", abs(results));
    plan.workdir = fs::current_path();
    plan.task = profile.task;
    plan.merge_resources = occ::io::TaskResources{};
    for (const std::string& id : order) {
        std::vector<std::string> words = common;
        words.insert(words.end(), {"--rows", keys_of[id], "--jobs", "1"});
        plan.tasks.push_back(occ::io::CommandLine(words));
    }
    plan.merge = occ::io::CommandLine(
        {self.string(), "report", abs(results), "--out", abs(report), "--force"});
    WriteJobPlan(plan, scheduler, to, {pack, input}, force);
    // The results directory exists before any task starts (tasks then only add runs to it).
    OpenResults(results, profile, true, {pack, input});
    std::printf(
        "%s: %zu tasks (one per missing run; %d of %zu done) and the report as the merge "
        "step, for %s\n",
        to.c_str(), order.size(), done, DistinctRuns(rows).size(), scheduler_name.c_str());
    if (scheduler == occ::io::Scheduler::kSlurm)
        std::printf("submit: %s/submit.sh   (--wait to wait for the report)\n", to.c_str());
    else
        std::printf("run every line of %s/tasks.sh (anywhere, in any order), then %s/merge.sh\n",
                    to.c_str(), to.c_str());
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"occnl-bench: the paper's tables as runnable rows, reports, the leaderboard",
                 "occnl-bench"};
    app.set_version_flag("--version", occ::ToolString("occnl-bench"));
    app.require_subcommand(1);

    std::vector<std::string> tables, rows;
    std::string profile, pack, input, results;
    RunnerOptions ro;

    CLI::App* list = app.add_subcommand("list", "The rows of the tables, their run ids and state");
    list->add_option("tables", tables, "Tables (I .. VII, table1 .. table7, all; default all)");
    list->add_option("--profile", profile, "Profile (benchmark/profiles/NAME.yaml or a path)");
    list->add_option("--pack", pack, "The OccNL pack the rows train on")->required();
    list->add_option("--results", results, "Results directory (shows each row's state)");
    list->add_option("--input", input, "Accepted (and unused) so that list takes run's arguments");
    list->add_option("--rows", rows, "Only these rows (II/asym-90/dpr-occ, II/asym-90/*, ...)")
        ->delimiter(',');

    CLI::App* run = app.add_subcommand("run", "Train and score what is missing");
    run->add_option("tables", tables, "Tables (I .. VII, table1 .. table7, all)")->required();
    run->add_option("--profile", profile, "Profile (benchmark/profiles/NAME.yaml or a path)")
        ->required();
    run->add_option("--pack", pack, "The OccNL pack")->required();
    run->add_option("--input", input, "SemanticKITTI root (input occupancy)")->required();
    run->add_option("--results", results, "Results directory")->required();
    run->add_option("--jobs", ro.jobs, "Runs at a time (the cores are shared out)")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    run->add_option("--rows", rows, "Only these rows (II/asym-90/dpr-occ, II/asym-90/*, ...)")
        ->delimiter(',');
    run->add_flag("--keep-predictions", ro.keep_predictions,
                  "Keep each run's predictions (4 MiB per valid frame) after scoring");
    bool dry_run = false;
    run->add_flag("--dry-run", dry_run, "Say what would run, run nothing");

    std::string report_out;
    bool force = false;

    std::string scheduler = "slurm", plan_to;
    CLI::App* plan = app.add_subcommand(
        "plan",
        "Write a job script: one task per missing run (Slurm job array, or plain "
        "commands), the report once all succeeded");
    plan->add_option("tables", tables, "Tables (I .. VII, table1 .. table7, all)")->required();
    plan->add_option("--profile", profile, "Profile (its scheduler: section sizes each task)")
        ->required();
    plan->add_option("--pack", pack, "The OccNL pack")->required();
    plan->add_option("--input", input, "SemanticKITTI root (input occupancy)")->required();
    plan->add_option("--results", results, "Results directory (made now if new)")->required();
    plan->add_option("--rows", rows, "Only these rows (II/asym-90/dpr-occ, II/asym-90/*, ...)")
        ->delimiter(',');
    plan->add_option("--scheduler", scheduler, "slurm (a job array) or shell (plain commands)")
        ->check(CLI::IsMember({"slurm", "shell"}))
        ->capture_default_str();
    plan->add_option("--to", plan_to, "Where the scripts go (a new directory)")->required();
    plan->add_option("--report", report_out, "The report the merge step writes")->required();
    plan->add_flag("--force", force, "Replace an earlier plan (plan.json) at --to");
    CLI::App* report = app.add_subcommand("report", "Tables beside the paper's, plots, findings");
    report->add_option("results", results, "Results directory")->required();
    report->add_option("--out", report_out, "Report directory (written all at once)")->required();
    report->add_flag("--force", force, "Replace an earlier report of occnl-bench at --out");

    SubmitOptions so;
    CLI::App* submit =
        app.add_subcommand("submit", "Add a method or predictions to the leaderboard");
    submit->add_option("--name", so.name, "Entry name (letters, digits, - and _)")->required();
    submit->add_option("--method", so.method_yaml, "A method YAML composed from registered parts");
    submit->add_option("--plugin", so.plugin,
                       "A method plugin (shared library) with --method-name");
    submit->add_option("--method-name", so.plugin_method, "The plugin's method to train");
    submit->add_option("--predictions", so.predictions,
                       "Predictions: a folder with one SemanticKITTI-layout folder per setting");
    submit->add_flag("--sandbox", so.sandbox,
                     "Run the plugin's training under bubblewrap (untrusted code)");
    submit->add_option("--sandbox-minutes", so.sandbox_minutes, "Wall-time limit per run")
        ->capture_default_str();
    submit->add_option("--author", so.author, "Who submits it");
    submit->add_option("--profile", profile, "Profile")->required();
    submit->add_option("--pack", pack, "The OccNL pack")->required();
    submit->add_option("--input", input, "SemanticKITTI root");
    submit->add_option("--results", results, "Results directory (holds the leaderboard)")
        ->required();
    submit->add_option("--jobs", ro.jobs, "Runs at a time")->check(CLI::PositiveNumber);
    submit->add_flag("--yes", so.trust, "Accept that the plugin's code runs on this machine");

    app.footer(
        "Examples:\n"
        "  occnl-bench list I II --profile cpu-small --pack out/demo/pack-occnl-v1\n"
        "  occnl-bench run I II III --profile cpu-small --pack out/demo/pack-occnl-v1 --input "
        "out/demo/kitti --results out/bench\n"
        "  occnl-bench report out/bench --out out/bench-report\n"
        "  occnl-bench plan I II III --profile cpu-small --pack PACK --input KITTI --results "
        "out/bench --report out/bench-report --to jobs/bench && jobs/bench/submit.sh\n"
        "  scripts/reproduce.sh [KITTI_ROOT]");
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        const int code = app.exit(e);
        return code == 0 ? 0 : 2;
    }
    try {
        if (*list) return List(tables, profile, pack, results, rows);
        if (*plan)
            return Plan(tables, profile, pack, input, results, rows, scheduler, plan_to, report_out,
                        force);
        if (*run) {
            const Profile p = LoadProfile(profile);
            const std::vector<PlannedRow> planned =
                Filter(PlanRows(p, SelectTables(tables), PackId(pack)), rows);
            if (dry_run) return List(tables, profile, pack, results, rows);
            std::fprintf(stderr, "occnl-bench: profile %s, %s\n", p.name.c_str(),
                         ScaledSummary(p).c_str());
            ro.pack = pack;
            ro.input = input;
            ro.results = results;
            const std::vector<std::string> failed = RunRows(p, planned, ro);
            if (!failed.empty()) {
                std::fprintf(stderr, "occnl-bench: error: %zu rows failed:", failed.size());
                for (const std::string& k : failed) std::fprintf(stderr, " %s", k.c_str());
                std::fprintf(stderr, " (RESULTS/runs/<run>/failed.json, train.log)\n");
                return 1;
            }
            return 0;
        }
        if (*report) {
            WriteReport(results, report_out, force);
            return 0;
        }
        if (*submit) {
            so.profile = profile;
            so.pack = pack;
            so.input = input;
            so.results = results;
            so.jobs = ro.jobs;
            return Submit(so);
        }
    } catch (const std::exception& e) {
        return occ::ReportError("occnl-bench", e);
    }
    return 0;
}
