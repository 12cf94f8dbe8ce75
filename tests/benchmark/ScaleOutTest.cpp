// Scale-out on a real Slurm cluster (docs/scale-out.md): slurm-cluster.sh starts slurmctld and
// slurmd on localhost from Debian's packages, with their own munge key and socket, for this test
// program; the job scripts of `occnl pack plan` and `occnl-bench plan` are submitted to it as
// users would. A sharded pack build equals the single-process pack byte for byte; a table run
// through Slurm equals the local runner's; an array task killed with scancel is redone by the
// re-submission; `srun --ntasks=2 occnl-train` trains as two ranks.
#include <gtest/gtest.h>

#include <chrono>
#include <map>
#include <thread>

#include "BenchFixture.hpp"
#include "TestUtil.hpp"

namespace occ::test {
namespace {

// The cluster, started once for the test program and stopped at its end.
class Cluster {
  public:
    static Cluster& Get() {
        static Cluster c;
        return c;
    }
    bool Up() const { return up_; }
    const std::string& Why() const { return why_; }
    /// "env SLURM_CONF=... " for the commands that talk to it.
    std::string Env() const { return "env SLURM_CONF=" + (dir_ / "slurm.conf").string() + " "; }
    ~Cluster() { Script("stop"); }

  private:
    Cluster() {
        const RunResult r = Script("start");
        up_ = r.code == 0;
        why_ = r.output;
    }
    RunResult Script(const std::string& what) const {
        return RunProgram("bash", std::string(OCCNL_TESTS_DIR) + "/benchmark/slurm-cluster.sh " +
                                      what + " " + dir_.path().string());
    }
    TempDir dir_;
    bool up_ = false;
    std::string why_;
};

#define OCCNL_NEEDS_CLUSTER() \
    OCCNL_NEEDS(Cluster::Get().Up(), "no localhost Slurm cluster: " << Cluster::Get().Why())

// Every regular file under `dir`: relative path -> bytes.
std::map<std::string, std::string> Files(const fs::path& dir) {
    std::map<std::string, std::string> out;
    for (const auto& e : fs::recursive_directory_iterator(dir))
        if (e.is_regular_file()) out[fs::relative(e.path(), dir).string()] = io::ReadText(e.path());
    return out;
}

RunResult Slurm(const std::string& command) {
    return RunProgram(Cluster::Get().Env() + "bash -c", "'" + command + "'");
}

// Waits until no job of the cluster is pending or running (at most `seconds`).
bool Drained(double seconds) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < until) {
        const RunResult q = Slurm("squeue -h -o %i");
        if (q.code == 0 && q.output.find_first_not_of(" \n") == std::string::npos) return true;
        std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
    return false;
}

TEST(SlurmScaleOut, APackBuiltAsAJobArrayEqualsTheSingleProcessPackByteForByte) {
    OCCNL_NEEDS_CLUSTER();
    TempDir d;
    const std::string kitti = PackData::Get().Root().string();
    const std::string recipe = RecipeFile(d.path());
    const std::string variants = " --variants refined,asym-50,trail-mild --recipe " + recipe;
    const RunResult ref = RunTool("pack build " + kitti + " " + (d / "ref").string() + variants);
    ASSERT_EQ(ref.code, 0) << ref.output;

    const RunResult plan =
        RunTool("pack plan " + kitti + " " + (d / "pack").string() + variants +
                " --shards 3 --cpus 1 --mem 1G --time 00:10:00 --to " + (d / "jobs").string());
    ASSERT_EQ(plan.code, 0) << plan.output;
    const std::string array = io::ReadText(d / "jobs/array.sbatch");
    EXPECT_NE(array.find("#SBATCH --array=0-2"), std::string::npos) << array;
    EXPECT_NE(array.find("#SBATCH --cpus-per-task=1"), std::string::npos) << array;
    EXPECT_NE(array.find("--shard 2/3"), std::string::npos) << array;
    EXPECT_NE(io::ReadText(d / "jobs/submit.sh").find("--dependency=afterok:"), std::string::npos);

    const RunResult run = Slurm((d / "jobs/submit.sh").string() + " --wait");
    ASSERT_EQ(run.code, 0) << run.output << io::ReadText(d / "jobs/plan.json");
    EXPECT_NE(run.output.find("array job"), std::string::npos) << run.output;
    // One log per task, one of the prepare step and one of the merge step.
    int logs = 0;
    for (const auto& e : fs::directory_iterator(d / "jobs/logs")) logs += e.is_regular_file();
    EXPECT_EQ(logs, 5);
    EXPECT_NE(run.output.find("prepare job"), std::string::npos) << run.output;

    // The pack's files, manifest included, are those of the single-process build; only the
    // builds' own per-process records (journal/HOST.PID.log) differ.
    const auto kept = [](std::map<std::string, std::string> files) {
        for (auto it = files.begin(); it != files.end();)
            it = it->first.rfind("journal/", 0) == 0 ? files.erase(it) : std::next(it);
        return files;
    };
    const auto a = kept(Files(d / "ref")), b = kept(Files(d / "pack"));
    ASSERT_GT(a.size(), 10u);
    ASSERT_TRUE(a.count("manifest.json"));
    std::string only;
    for (const auto& [k, v] : a)
        if (!b.count(k)) only += " ref:" + k;
    for (const auto& [k, v] : b)
        if (!a.count(k)) only += " slurm:" + k;
    EXPECT_EQ(only, "");
    for (const auto& [k, v] : a)
        if (b.count(k)) {
            EXPECT_TRUE(b.at(k) == v) << k << " differs";
        }
    const RunResult verify = RunTool("pack verify " + (d / "pack").string());
    EXPECT_EQ(verify.code, 0) << verify.output;
}

// A profile like smoke (2 epochs), or `long` epochs for the scancel test, with its scheduler
// section.
fs::path Profile(const fs::path& dir, const std::string& name, int epochs) {
    const fs::path p =
        SmokeProfile(dir, name,
                     "{epochs: " + std::to_string(epochs) + ", lr_steps: [" +
                         std::to_string(epochs) + "], validate_every: 0, batch_size: 2}");
    std::string text = io::ReadText(p);
    text += "scheduler: {cpus: 1, memory: 1G, time: \"00:10:00\"}\n";
    WriteText(p, text);
    return p;
}

std::string BenchEnv(const fs::path& b) { return "env OCCNL_BENCH_DIR=" + b.string() + " "; }

std::map<std::string, nlohmann::json> Results(const fs::path& results) {
    std::map<std::string, nlohmann::json> out;
    for (const auto& e : fs::directory_iterator(results / "runs"))
        if (fs::exists(e.path() / "result.json"))
            out[e.path().filename().string()] = ReadJson(e.path() / "result.json");
    return out;
}

TEST(SlurmScaleOut, ATableThroughSlurmEqualsTheLocalRunnerAndAScancelledTaskIsRedone) {
    OCCNL_NEEDS_CLUSTER();
    TempDir d;
    const fs::path b = BenchDirWith(
        d.path(),
        "  - {id: asym-90/base, cells: [\"90 %\", Base], variant: asym-90, method: base}\n"
        "  - {id: asym-90/agce, cells: [\"90 %\", AGCE], variant: asym-90, method: agce}\n");
    const fs::path profile = Profile(d.path(), "slurm", 2);
    const std::string common = " II --profile " + profile.string() + BenchData::Get().Data();
    const std::string bench = BenchEnv(b) + OCCNL_BENCH_PATH;

    // One core, as each Slurm task has (--cpus 1): the same threads, so the same float sums.
    const RunResult local = RunProgram("taskset -c 0 " + bench,
                                       "run" + common + " --results " + (d / "local").string());
    ASSERT_EQ(local.code, 0) << local.output;
    const RunResult plan =
        RunProgram(bench, "plan" + common + " --results " + (d / "slurm").string() + " --report " +
                              (d / "report").string() + " --to " + (d / "jobs").string());
    ASSERT_EQ(plan.code, 0) << plan.output;
    EXPECT_NE(plan.output.find("2 tasks"), std::string::npos) << plan.output;
    const RunResult run = RunProgram(BenchEnv(b) + Cluster::Get().Env() + "bash",
                                     (d / "jobs/submit.sh").string() + " --wait");
    ASSERT_EQ(run.code, 0) << run.output;
    EXPECT_TRUE(fs::exists(d / "report/report.json"));
    const auto l = Results(d / "local"), s = Results(d / "slurm");
    ASSERT_EQ(l.size(), 2u);
    ASSERT_EQ(s.size(), 2u);
    for (const auto& [id, r] : l) {
        ASSERT_TRUE(s.count(id)) << id;
        EXPECT_EQ(s.at(id).at("iou"), r.at("iou")) << id;
        EXPECT_EQ(s.at(id).at("miou"), r.at("miou")) << id;
        EXPECT_EQ(s.at(id).at("class_iou"), r.at("class_iou")) << id;
    }
    // Planning again finds nothing missing: the merge step alone.
    const RunResult again =
        RunProgram(bench, "plan" + common + " --results " + (d / "slurm").string() + " --report " +
                              (d / "report").string() + " --to " + (d / "jobs2").string());
    ASSERT_EQ(again.code, 0) << again.output;
    EXPECT_NE(again.output.find("0 tasks"), std::string::npos) << again.output;
    EXPECT_FALSE(fs::exists(d / "jobs2/array.sbatch"));

    // scancel: a long row is cancelled after its first checkpoint; the merge step is then
    // cancelled too (its dependency can never be met); submitting again finishes the row.
    const fs::path long_profile = Profile(d.path(), "long", 40);
    const std::string long_common =
        " II --profile " + long_profile.string() + BenchData::Get().Data();
    const fs::path results = d / "cancelled";
    ASSERT_EQ(RunProgram(bench, "plan" + long_common + " --results " + results.string() +
                                    " --rows II/asym-90/base --report " + (d / "report3").string() +
                                    " --to " + (d / "jobs3").string())
                  .code,
              0);
    const RunResult submitted =
        RunProgram(BenchEnv(b) + Cluster::Get().Env() + "bash", (d / "jobs3/submit.sh").string());
    ASSERT_EQ(submitted.code, 0) << submitted.output;
    const auto at = submitted.output.find("array job ");
    ASSERT_NE(at, std::string::npos) << submitted.output;
    const std::string job =
        submitted.output.substr(at + 10, submitted.output.find(':', at) - at - 10);
    const bool checkpointed = WaitForCheckpoint(results, "epoch-1.pt");
    ASSERT_TRUE(checkpointed);
    // While its task trains it, `list` says so.
    const std::string list = "list" + long_common + " --results " + results.string();
    const RunResult training = RunProgram(bench, list);
    EXPECT_NE(training.output.find(" training"), std::string::npos) << training.output;
    const RunResult cancel = Slurm("scancel " + job + "_0");
    ASSERT_EQ(cancel.code, 0) << cancel.output;
    ASSERT_TRUE(Drained(60)) << Slurm("squeue").output;
    EXPECT_TRUE(Results(results).empty());  // the row did not finish
    const RunResult partial = RunProgram(bench, list);
    EXPECT_NE(partial.output.find(" partial"), std::string::npos) << partial.output;
    EXPECT_FALSE(fs::exists(d / "report3"));  // and the merge did not run

    const RunResult resubmitted = RunProgram(BenchEnv(b) + Cluster::Get().Env() + "bash",
                                             (d / "jobs3/submit.sh").string() + " --wait");
    ASSERT_EQ(resubmitted.code, 0) << resubmitted.output;
    ASSERT_EQ(Results(results).size(), 1u);
    EXPECT_TRUE(fs::exists(d / "report3/report.json"));
    // The second task resumed the cancelled run from its checkpoint.
    bool resumed = false;
    for (const auto& e : fs::directory_iterator(results / "runs"))
        resumed =
            resumed || io::ReadText(e.path() / "train.log").find("--resume") != std::string::npos;
    EXPECT_TRUE(resumed);
}

// No cluster needed: the runner itself starts each run as two ranks (scheduler.processes), and
// the run id says so.
TEST(ScaleOut, AProfileWithTwoProcessesTrainsEachRunAsTwoRanks) {
    TempDir d;
    const fs::path b = BenchDirWith(
        d.path(),
        "  - {id: asym-90/base, cells: [\"90 %\", Base], variant: asym-90, method: base}\n");
    const fs::path one = SmokeProfile(d.path(), "one");
    const fs::path two = SmokeProfile(d.path(), "two");
    WriteText(two, io::ReadText(two) + "scheduler: {processes: 2}\n");
    const std::string bench = BenchEnv(b) + OCCNL_BENCH_PATH;
    const RunResult r =
        RunProgram(bench, "run II --profile " + two.string() + BenchData::Get().Data() +
                              " --results " + (d / "two").string());
    ASSERT_EQ(r.code, 0) << r.output;
    const auto results = Results(d / "two");
    ASSERT_EQ(results.size(), 1u);
    const std::string id = results.begin()->first;
    const nlohmann::json log = ReadJson(d / "two/runs" / id / "train/log.json");
    EXPECT_EQ(log["processes"], 2);
    EXPECT_TRUE(fs::exists(d / "two/runs" / id / "train.rank1.log"));
    const RunResult listed =
        RunProgram(bench, "list II --profile " + one.string() + BenchData::Get().Data());
    ASSERT_EQ(listed.code, 0) << listed.output;
    EXPECT_EQ(listed.output.find(id), std::string::npos) << "one process has another run id";
}

// Two runners started together on one results directory (as array tasks on a shared file
// system) share out the runs: both succeed, every run is trained exactly once, and rows.json has
// every row.
TEST(ScaleOut, TwoRunnersOnOneResultsDirectoryTrainEachRunOnce) {
    TempDir d;
    const fs::path b = BenchDirWith(
        d.path(),
        "  - {id: asym-90/base, cells: [\"90 %\", Base], variant: asym-90, method: base}\n"
        "  - {id: asym-90/agce, cells: [\"90 %\", AGCE], variant: asym-90, method: agce}\n"
        "  - {id: asym-90/anl, cells: [\"90 %\", ANL], variant: asym-90, method: anl}\n");
    const fs::path profile = SmokeProfile(d.path(), "shared");
    const std::string cmd = BenchEnv(b) + OCCNL_BENCH_PATH + " run II --profile " +
                            profile.string() + BenchData::Get().Data() + " --results " +
                            (d / "results").string();
    // The directory exists first (as occnl-bench plan makes it), then both start at once.
    ASSERT_EQ(RunProgram(BenchEnv(b) + OCCNL_BENCH_PATH,
                         "plan II --profile " + profile.string() + BenchData::Get().Data() +
                             " --results " + (d / "results").string() + " --report " +
                             (d / "report").string() + " --to " + (d / "jobs").string())
                  .code,
              0);
    const RunResult both = RunProgram(
        "bash -c", "'(" + cmd + " > " + (d / "a.log").string() + " 2>&1; echo a=$?) & (" + cmd +
                       " > " + (d / "b.log").string() + " 2>&1; echo b=$?) & wait'");
    EXPECT_NE(both.output.find("a=0"), std::string::npos)
        << both.output << io::ReadText(d / "a.log");
    EXPECT_NE(both.output.find("b=0"), std::string::npos)
        << both.output << io::ReadText(d / "b.log");
    const auto results = Results(d / "results");
    EXPECT_EQ(results.size(), 3u);
    for (const auto& [id, r] : results) {
        const std::string log = io::ReadText(d / "results/runs" / id / "train.log");
        std::size_t starts = 0;
        for (std::size_t at = log.find("# occnl-bench "); at != std::string::npos;
             at = log.find("# occnl-bench ", at + 1))
            ++starts;
        EXPECT_EQ(starts, 1u) << id << " was trained " << starts << " times";
    }
    const nlohmann::json rows = ReadJson(d / "results/rows.json");
    EXPECT_EQ(rows.size(), 3u) << rows.dump();
}

TEST(SlurmScaleOut, SrunWithTwoTasksTrainsAsTwoRanks) {
    OCCNL_NEEDS_CLUSTER();
    TempDir d;
    WriteText(d / "c.yaml",
              "name: srun\n"
              "data: {train_variant: refined, train_sequences: [0], valid_sequences: [], "
              "downsample: 2, workers: 0, max_train_frames: 4}\n"
              "train: {epochs: 1, batch_size: 1, lr: 0.003, threads: 1}\n");
    const std::string train = std::string(OCCNL_TRAIN_PATH) + " --config " +
                              (d / "c.yaml").string() + BenchData::Get().Data() + " --out " +
                              (d / "run").string();
    const RunResult r =
        Slurm("sbatch --wait --ntasks=2 --cpus-per-task=1 --output=" + (d / "job.out").string() +
              " --wrap \"srun " + train + " --dist-timeout 60\"");
    ASSERT_EQ(r.code, 0) << r.output << io::ReadText(d / "job.out");
    const nlohmann::json log = ReadJson(d / "run/log.json");
    EXPECT_EQ(log["processes"], 2);
    EXPECT_EQ(log["epochs"][0]["steps"], 2);  // 4 frames, batch 1, 2 ranks
    EXPECT_NE(io::ReadText(d / "job.out").find("rank 1 of 2"), std::string::npos);
}

}  // namespace
}  // namespace occ::test
