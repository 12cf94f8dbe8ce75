// Job scripts (occ/io/JobScript.hpp): quoting that the shell reads back word for word, the
// shell scheduler's task list run by bash, and the output rules (all at once, never into a
// directory of someone else's, --force for an earlier plan only).
#include <gtest/gtest.h>

#include "TestUtil.hpp"
#include "ToolRunner.hpp"
#include "occ/core/Error.hpp"
#include "occ/io/Files.hpp"
#include "occ/io/JobScript.hpp"

namespace occ::io {
namespace {

TEST(JobScript, QuotedWordsReachTheProgramUnchanged) {
    test::TempDir d;
    const std::vector<std::string> words = {"printf", "[%s]\\n", "plain",      "two words",
                                            "it's",   "$HOME",   "a\"b",       "*",
                                            "",       "x;y",     "--shard=1/3"};
    EXPECT_EQ(ShellQuote("plain"), "plain");
    EXPECT_EQ(ShellQuote("--shard=1/3"), "--shard=1/3");
    EXPECT_EQ(ShellQuote("it's"), "'it'\\''s'");
    test::WriteText(d / "cmd.sh", CommandLine(words) + "\n");
    const test::RunResult r = test::RunProgram("bash", (d / "cmd.sh").string());
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_EQ(r.output,
              "[plain]\n[two words]\n[it's]\n[$HOME]\n[a\"b]\n[*]\n[]\n[x;y]\n[--shard=1/3]\n");
}

JobPlan Plan(const fs::path& dir) {
    JobPlan p;
    p.name = "occnl-test";
    p.what = "a test plan";
    p.workdir = dir;
    for (int i = 0; i < 3; ++i)
        p.tasks.push_back(
            CommandLine({"sh", "-c", "echo task " + std::to_string(i) + " >> out.txt"}));
    p.prepare = "echo prepared >> out.txt";
    p.merge = "echo merged >> out.txt";
    p.task.cpus = 2;
    p.task.memory = "3G";
    p.task.time = "00:05:00";
    p.task.gpus = 1;
    p.sbatch = {"--account=lab"};
    return p;
}

TEST(JobScript, TheShellPlanRunsEveryTaskThenTheMerge) {
    test::TempDir d;
    WriteJobPlan(Plan(d.path()), Scheduler::kShell, d / "plan", {}, false);
    EXPECT_FALSE(fs::exists(d / "plan/submit.sh"));
    EXPECT_NE(ReadText(d / "plan/tasks.sh").find("Run prepare.sh first"), std::string::npos);
    ASSERT_EQ(test::RunProgram("bash", (d / "plan/prepare.sh").string()).code, 0);
    ASSERT_EQ(test::RunProgram("bash", (d / "plan/tasks.sh").string()).code, 0);
    ASSERT_EQ(test::RunProgram("bash", (d / "plan/merge.sh").string()).code, 0);
    EXPECT_EQ(ReadText(d / "out.txt"), "prepared\ntask 0\ntask 1\ntask 2\nmerged\n");
}

TEST(JobScript, TheSlurmPlanAsksForTheResourcesAndPicksItsTaskByArrayIndex) {
    test::TempDir d;
    WriteJobPlan(Plan(d.path()), Scheduler::kSlurm, d / "plan", {}, false);
    const std::string array = ReadText(d / "plan/array.sbatch");
    for (const std::string line :
         {"#SBATCH --array=0-2", "#SBATCH --cpus-per-task=2", "#SBATCH --mem=3G",
          "#SBATCH --time=00:05:00", "#SBATCH --gres=gpu:1", "#SBATCH --account=lab",
          "#SBATCH --job-name=occnl-test"})
        EXPECT_NE(array.find(line + "\n"), std::string::npos) << line;
    // Without Slurm, the script runs one task by its index (as an array task would) and refuses
    // an index or a count outside the plan.
    const auto task = [&](const std::string& env) {
        return test::RunProgram("env " + env + " bash", (d / "plan/array.sbatch").string());
    };
    EXPECT_EQ(task("SLURM_ARRAY_TASK_ID=1 SLURM_ARRAY_TASK_COUNT=3").code, 0);
    EXPECT_EQ(ReadText(d / "out.txt"), "task 1\n");
    EXPECT_NE(task("SLURM_ARRAY_TASK_ID=3 SLURM_ARRAY_TASK_COUNT=3").code, 0);
    EXPECT_NE(task("SLURM_ARRAY_TASK_ID=0 SLURM_ARRAY_TASK_COUNT=4").code, 0);
    EXPECT_NE(task("").code, 0);
    EXPECT_EQ(ReadText(d / "out.txt"), "task 1\n");
    const std::string submit = ReadText(d / "plan/submit.sh");
    EXPECT_NE(submit.find("--dependency=afterok:"), std::string::npos);
    EXPECT_NE(submit.find("--kill-on-invalid-dep=yes"), std::string::npos);
    // The array waits for the prepare job.
    EXPECT_TRUE(fs::exists(d / "plan/prepare.sbatch"));
    EXPECT_NE(submit.find("prepare=$(sbatch --parsable \"$here/prepare.sbatch\")"),
              std::string::npos)
        << submit;
    EXPECT_NE(submit.find("--parsable \"${after[@]}\" \"$here/array.sbatch\""), std::string::npos)
        << submit;
}

// #33 case 14: a path with a newline went raw into the scripts' comment line, and tasks.sh ran the
// path's second line as a command. Nothing is written then.
TEST(JobScript, APathWithANewlineIsRefusedBeforeAnyScriptIsWritten) {
    test::TempDir d;
    JobPlan bad = Plan(d.path());
    bad.what = "pack of " + (d / "x\ntouch pwned").string();
    EXPECT_NE(test::ErrorOf([&] {
                  WriteJobPlan(bad, Scheduler::kShell, d / "plan", {}, false);
              }).find("the plan holds a newline or another control character (pack of "),
              std::string::npos);
    bad = Plan(d.path());
    bad.tasks.push_back(CommandLine({"occnl", "voxelize", "a\rb"}));
    EXPECT_NE(
        test::ErrorOf([&] {
            WriteJobPlan(bad, Scheduler::kSlurm, d / "plan", {}, false);
        }).find("a task holds a newline or another control character (occnl voxelize 'a\\x0db')"),
        std::string::npos);
    EXPECT_NE(test::ErrorOf([&] {
                  WriteJobPlan(Plan(d.path()), Scheduler::kShell, d / "a\nb", {}, false);
              }).find("the plan directory holds a newline"),
              std::string::npos);
    EXPECT_FALSE(fs::exists(d / "plan"));
    EXPECT_FALSE(fs::exists(d / "a\nb"));
    // Through the command: occnl pack plan with an OUT whose name has a newline.
    const test::RunResult r =
        test::RunTool("pack plan " + d.path().string() + " '" + (d / "out\nrm -rf x").string() +
                      "' --to " + (d / "jobs").string());
    EXPECT_EQ(r.code, 1) << r.output;
    EXPECT_NE(r.output.find("holds a newline or another control character"), std::string::npos)
        << r.output;
    EXPECT_FALSE(fs::exists(d / "jobs"));
}

TEST(JobScript, APlanIsWrittenOnlyWhereNothingElseIs) {
    test::TempDir d;
    fs::create_directories(d / "theirs");
    test::WriteText(d / "theirs/notes.txt", "mine");
    EXPECT_THROW(WriteJobPlan(Plan(d.path()), Scheduler::kSlurm, d / "theirs", {}, true), Error);
    EXPECT_EQ(ReadText(d / "theirs/notes.txt"), "mine");
    EXPECT_FALSE(fs::exists(d / "theirs/plan.json"));
    // Not into an input.
    EXPECT_THROW(WriteJobPlan(Plan(d.path()), Scheduler::kSlurm, d / "in/plan", {d / "in"}, false),
                 Error);
    // An earlier plan: only with force.
    WriteJobPlan(Plan(d.path()), Scheduler::kSlurm, d / "plan", {}, false);
    EXPECT_THROW(WriteJobPlan(Plan(d.path()), Scheduler::kShell, d / "plan", {}, false), Error);
    WriteJobPlan(Plan(d.path()), Scheduler::kShell, d / "plan", {}, true);
    EXPECT_FALSE(fs::exists(d / "plan/array.sbatch"));
    JobPlan bad = Plan(d.path());
    bad.name = "no spaces";
    EXPECT_THROW(WriteJobPlan(bad, Scheduler::kSlurm, d / "bad", {}, false), Error);
}

}  // namespace
}  // namespace occ::io
