// occnl-bench end to end with a smoke-sized profile on the pack tests' synthetic data: run, kill
// mid-row and resume (to the same numbers as an uninterrupted run), keep going past a failing
// row, dedup, stale rows, reports, and a results directory that is not ours.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <thread>

#include "BenchFixture.hpp"
#include "Plan.hpp"
#include "Spec.hpp"

namespace occ::test {
namespace {

std::string Env(const fs::path& bench_dir) { return "OCCNL_BENCH_DIR=" + bench_dir.string() + " "; }

RunResult Bench(const fs::path& bench_dir, const std::string& args) {
    return RunProgram(Env(bench_dir) + OCCNL_BENCH_PATH, args);
}

TEST(Runner, AKilledRowResumesToTheNumbersOfAnUninterruptedRun) {
    TempDir d;
    const fs::path b = BenchDirWith(
        d.path(),
        "  - {id: asym-90/sntd, cells: [\"90 %\", SNTD], variant: asym-90, method: sntd}\n");
    const fs::path profile =
        SmokeProfile(d.path(), "long", "{epochs: 30, lr_steps: [25], validate_every: 0}");
    const std::string common = " II --profile " + profile.string() + BenchData::Get().Data();
    const fs::path results = d / "killed";
    // Start the runner, wait for the row's second checkpoint, then SIGKILL the runner (its
    // occnl-train child dies with it).
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
        const std::string cmd = "exec env " + Env(b) + OCCNL_BENCH_PATH + " run" + common +
                                " --results " + results.string() + " > " +
                                (d / "first.log").string() + " 2>&1";
        ::execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
        ::_exit(127);
    }
    const bool checkpointed = WaitForCheckpoint(results, "epoch-2.pt");
    ::kill(pid, SIGKILL);
    int status = 0;
    ::waitpid(pid, &status, 0);
    ASSERT_TRUE(checkpointed) << io::ReadText(d / "first.log");
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    const RunResult listed = Bench(b, "list" + common + " --results " + results.string());
    EXPECT_NE(listed.output.find("partial"), std::string::npos) << listed.output;

    const RunResult resumed = Bench(b, "run" + common + " --results " + results.string());
    ASSERT_EQ(resumed.code, 0) << resumed.output;
    EXPECT_NE(resumed.output.find("resuming II/asym-90/sntd"), std::string::npos) << resumed.output;
    const RunResult whole = Bench(b, "run" + common + " --results " + (d / "whole").string());
    ASSERT_EQ(whole.code, 0) << whole.output;
    const auto one = [](const fs::path& r) {
        for (const auto& e : fs::directory_iterator(r / "runs"))
            return ReadJson(e.path() / "result.json");
        return nlohmann::json();
    };
    const nlohmann::json a = one(results), c = one(d / "whole");
    EXPECT_EQ(a.at("run_id"), c.at("run_id"));
    EXPECT_EQ(a.at("epochs").get<int>(), 30);
    EXPECT_EQ(a.at("iou").get<double>(), c.at("iou").get<double>());
    EXPECT_EQ(a.at("miou").get<double>(), c.at("miou").get<double>());
    EXPECT_EQ(a.at("class_iou"), c.at("class_iou"));
    // Done rows are not run again.
    const RunResult again = Bench(b, "run" + common + " --results " + results.string());
    EXPECT_NE(again.output.find("1 done, 0 to run"), std::string::npos) << again.output;
}

TEST(Runner, KeepsGoingPastAFailedRowDedupsAndReports) {
    TempDir d;
    const fs::path b = BenchDirWith(
        d.path(),
        "  - {id: asym-90/agce, cells: [\"90 %\", AGCE], variant: asym-90, method: agce}\n"
        "  - {id: asym-33/agce, cells: [\"33 %\", AGCE], variant: asym-33, method: agce}\n"
        "  - {id: asym-90/again, cells: [\"90 %\", AGCE again], variant: asym-90, method: agce, "
        "overrides: {q: 1.5}}\n");
    const fs::path profile = SmokeProfile(d.path(), "t");
    const fs::path results = d / "results";
    const std::string common = " II --profile " + profile.string() + BenchData::Get().Data();
    const RunResult run = Bench(b, "run" + common + " --results " + results.string());
    EXPECT_EQ(run.code, 1) << run.output;
    EXPECT_NE(run.output.find("3 rows, 2 distinct runs"), std::string::npos) << run.output;
    EXPECT_NE(run.output.find("error: 1 rows failed: II/asym-33/agce"), std::string::npos)
        << run.output;
    const RunResult listed = Bench(b, "list" + common + " --results " + results.string());
    EXPECT_NE(listed.output.find("2 done 1 failed"), std::string::npos) << listed.output;
    EXPECT_NE(listed.output.find("(shared by 2 rows)"), std::string::npos) << listed.output;
    bool failed_named = false;
    for (const auto& e : fs::directory_iterator(results / "runs"))
        if (fs::exists(e.path() / "failed.json"))
            failed_named =
                ReadJson(e.path() / "failed.json").at("error").get<std::string>().find("asym-33") !=
                std::string::npos;
    EXPECT_TRUE(failed_named);

    // The report: every format, provenance, the failed row shown as such; then --force.
    const fs::path report = d / "report";
    const RunResult rep = Bench(b, "report " + results.string() + " --out " + report.string());
    ASSERT_EQ(rep.code, 0) << rep.output;
    const std::string md = io::ReadText(report / "report.md");
    EXPECT_NE(md.find("These are not the paper's numbers"), std::string::npos);
    EXPECT_NE(md.find("profile `t`"), std::string::npos);
    EXPECT_NE(md.find("(a test profile): a test."), std::string::npos) << md;
    EXPECT_NE(md.find(bench::PackId(BenchData::Get().Pack())), std::string::npos);
    EXPECT_NE(md.find("| 33 % | AGCE | 0 of 1 | failed |"), std::string::npos) << md;
    EXPECT_NE(md.find("| 90 % | AGCE | "), std::string::npos);
    EXPECT_NE(io::ReadText(report / "report.tex").find("\\begin{tabular}"), std::string::npos);
    EXPECT_NE(io::ReadText(report / "report.html").find("data-row=\"asym-90/agce\""),
              std::string::npos);
    EXPECT_TRUE(fs::exists(report / "plots" / "classes-at-90.png"));
    EXPECT_EQ(ReadJson(report / "report.json").at("findings").size(), 15u);
    const RunResult twice = Bench(b, "report " + results.string() + " --out " + report.string());
    EXPECT_EQ(twice.code, 1);
    EXPECT_NE(twice.output.find("--force"), std::string::npos) << twice.output;
    EXPECT_EQ(
        Bench(b, "report " + results.string() + " --out " + report.string() + " --force").code, 0);
    for (const auto& e : fs::directory_iterator(d.path()))
        EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos) << e.path();
    // A directory that is not a report is never replaced.
    fs::create_directories(d / "mine");
    WriteText(d / "mine" / "notes.txt", "mine");
    EXPECT_EQ(
        Bench(b, "report " + results.string() + " --out " + (d / "mine").string() + " --force")
            .code,
        1);
    EXPECT_EQ(io::ReadText(d / "mine" / "notes.txt"), "mine");

    // A changed profile makes the done rows stale.
    SmokeProfile(d.path(), "t", "{epochs: 2, lr_steps: [2], validate_every: 0, lr: 0.002}");
    const RunResult stale = Bench(b, "list" + common + " --results " + results.string());
    EXPECT_NE(stale.output.find("stale"), std::string::npos) << stale.output;
}

TEST(Runner, SeedsAreRunsOfTheirOwnAndTheReportGivesTheirIntervals) {
    TempDir d;
    const fs::path b = BenchDirWith(d.path(),
                                    "  - {id: asym-90/base, cells: [\"90 %\", base], variant: "
                                    "asym-90, method: base, seeds: [1, 2]}\n");
    const fs::path profile = SmokeProfile(d.path(), "s");
    const fs::path results = d / "results";
    const std::string common = " II --profile " + profile.string() + BenchData::Get().Data();
    const RunResult run = Bench(b, "run" + common + " --results " + results.string());
    ASSERT_EQ(run.code, 0) << run.output;
    EXPECT_NE(run.output.find("starting II/asym-90/base/seed-1"), std::string::npos) << run.output;
    EXPECT_NE(run.output.find("starting II/asym-90/base/seed-2"), std::string::npos) << run.output;
    // Two runs with their own ids, each recording its seed, in its configuration too.
    const nlohmann::json index = ReadJson(results / "rows.json");
    ASSERT_EQ(index.size(), 2u) << index.dump();
    const std::string one = index.at("II/asym-90/base/seed-1"),
                      two = index.at("II/asym-90/base/seed-2");
    EXPECT_NE(one, two);
    EXPECT_EQ(ReadJson(results / "runs" / one / "result.json").at("seed").get<int>(), 1);
    EXPECT_EQ(ReadJson(results / "runs" / two / "result.json").at("seed").get<int>(), 2);
    EXPECT_NE(io::ReadText(results / "runs" / two / "config.yaml").find("seed: 2"),
              std::string::npos);
    const double m1 = ReadJson(results / "runs" / one / "result.json").at("miou");
    const double m2 = ReadJson(results / "runs" / two / "result.json").at("miou");
    // One seed alone can be selected; done seeds are not run again.
    const RunResult sel = Bench(
        b, "list" + common + " --results " + results.string() + " --rows II/asym-90/base/seed-2");
    EXPECT_NE(sel.output.find("1 rows, 1 distinct runs: 1 done"), std::string::npos) << sel.output;

    const fs::path report = d / "report";
    const RunResult rep = Bench(b, "report " + results.string() + " --out " + report.string());
    ASSERT_EQ(rep.code, 0) << rep.output;
    const nlohmann::json row = ReadJson(report / "report.json").at("tables").at("II").at("rows")[0];
    const nlohmann::json& mi = row.at("ours").at("miou_interval");
    EXPECT_EQ(mi.at("n").get<int>(), 2);
    EXPECT_NEAR(mi.at("mean").get<double>(), (m1 + m2) / 2, 1e-9);
    // Two seeds: t(0.975, 1) = 12.706 times |m1 - m2| / sqrt(2) / sqrt(2).
    EXPECT_NEAR(mi.at("half_width").get<double>(), 12.7062 * std::fabs(m1 - m2) / 2, 1e-3);
    EXPECT_EQ(row.at("ours").at("per_seed").size(), 2u);
    EXPECT_EQ(row.at("ours").at("class_intervals").at("car").at("n").get<int>(), 2);
    const std::string md = io::ReadText(report / "report.md");
    EXPECT_NE(md.find("| 90 % | base | 2 of 2 | "), std::string::npos) << md;
    EXPECT_NE(md.find(" ± "), std::string::npos) << md;
    EXPECT_NE(md.find("95 % Student t-interval"), std::string::npos);
    // A seed not done yet: the row shows the seeds that are, and the other as missing (its
    // run is the plan's own, so not stale although seed 1's run is done).
    fs::remove(results / "runs" / two / "result.json");
    fs::remove_all(results / "runs" / two / "train" / "checkpoints");
    ASSERT_EQ(
        Bench(b, "report " + results.string() + " --out " + report.string() + " --force").code, 0);
    const nlohmann::json half =
        ReadJson(report / "report.json").at("tables").at("II").at("rows")[0];
    EXPECT_EQ(half.at("state"), "1 missing");
    EXPECT_EQ(half.at("ours").at("miou_interval").at("n").get<int>(), 1);
    EXPECT_NEAR(half.at("ours").at("miou").get<double>(), m1, 1e-12);
    EXPECT_NE(io::ReadText(report / "report.md").find("| 90 % | base | 1 of 2 | "),
              std::string::npos);
}

TEST(Runner, TheCameraModelsRowsRunAndAreReported) {
    // The smoke-camera profile's tiny ProtoOcc on the test grid (coarsened 2x, as the LiDAR smoke
    // test's): a base and a DPR-Occ row, scored by the runner from their predictions.
    TempDir d;
    const fs::path b = BenchDirWith(d.path(),
                                    "  - {id: asym-90/base, cells: [\"90 %\", base], variant: "
                                    "asym-90, method: base}\n"
                                    "  - {id: asym-90/dpr-occ, cells: [\"90 %\", DPR-Occ], "
                                    "variant: asym-90, method: dpr-occ}\n");
    std::string profile = io::ReadText(bench::BenchDir() / "profiles" / "smoke-camera.yaml");
    profile.replace(profile.find("downsample: 4"), 13, "downsample: 2");
    profile.replace(profile.find("trainer_config: protoocc-small.yaml"), 35,
                    "trainer_config: " + (bench::BenchDir().parent_path() / "trainer" / "configs" /
                                          "protoocc-small.yaml")
                                             .string());
    WriteText(d / "cam.yaml", profile);
    const fs::path results = d / "results";
    const RunResult run = Bench(b, "run II --profile " + (d / "cam.yaml").string() +
                                       BenchData::Get().Data() + " --results " + results.string());
    ASSERT_EQ(run.code, 0) << run.output;
    const nlohmann::json index = ReadJson(results / "rows.json");
    ASSERT_EQ(index.size(), 2u) << index.dump();
    for (const auto& [row, id] : index.items()) {
        const nlohmann::json r = ReadJson(results / "runs" / id.get<std::string>() / "result.json");
        EXPECT_GT(r.at("iou").get<double>(), 0.0) << row;
        const std::string config =
            io::ReadText(results / "runs" / id.get<std::string>() / "config.yaml");
        EXPECT_NE(config.find("name: protoocc"), std::string::npos) << config;
        EXPECT_NE(config.find("width: 160"), std::string::npos) << config;
    }
    const fs::path report = d / "report";
    ASSERT_EQ(Bench(b, "report " + results.string() + " --out " + report.string()).code, 0);
    const std::string md = io::ReadText(report / "report.md");
    EXPECT_NE(md.find("| 90 % | DPR-Occ |"), std::string::npos) << md;
    EXPECT_NE(md.find("a smoke test of the camera model"), std::string::npos) << md;
}

TEST(Runner, StopsWhenTheTrainerCannotBeStarted) {
    TempDir d;
    const RunResult r =
        RunProgram("OCCNL_TRAIN=" + (d / "no-such-occnl-train").string() + " " + OCCNL_BENCH_PATH,
                   "run I --profile smoke" + BenchData::Get().Data() + " --results " +
                       (d / "results").string());
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.output.find("cannot run " + (d / "no-such-occnl-train").string()),
              std::string::npos)
        << r.output;
    EXPECT_NE(r.output.find("4 runs were not started"), std::string::npos) << r.output;
}

TEST(Runner, RefusesAResultsDirectoryItDidNotMake) {
    TempDir d;
    fs::create_directories(d / "data");
    WriteText(d / "data" / "scan.bin", "precious");
    const RunResult r = RunBench("run I --rows I/asym-0 --profile smoke" + BenchData::Get().Data() +
                                 " --results " + (d / "data").string());
    EXPECT_EQ(r.code, 1);
    EXPECT_NE(r.output.find("was not made by occnl-bench"), std::string::npos) << r.output;
    std::size_t files = 0;
    for (const auto& e : fs::directory_iterator(d / "data")) {
        (void)e;
        ++files;
    }
    EXPECT_EQ(files, 1u);
    EXPECT_EQ(io::ReadText(d / "data" / "scan.bin"), "precious");
    // #33 case 11: a results directory inside the pack or the dataset was written before the
    // trainer refused it (the pack then failed `pack verify`). Refused before anything is written.
    for (const fs::path& inside :
         {BenchData::Get().Pack() / "results", BenchData::Get().Kitti() / "results"}) {
        for (const std::string& command :
             {std::string("run I --rows I/asym-0"),
              "plan I --to " + (d / "jobs").string() + " --report " + (d / "report").string()}) {
            const RunResult in = RunBench(command + " --profile smoke" + BenchData::Get().Data() +
                                          " --results " + inside.string());
            EXPECT_EQ(in.code, 1) << in.output;
            EXPECT_NE(in.output.find(inside.string() + ": is inside the input "), std::string::npos)
                << in.output;
            EXPECT_FALSE(fs::exists(inside)) << command;
        }
    }
    EXPECT_EQ(RunTool("pack verify " + BenchData::Get().Pack().string()).code, 0);
    // Usage errors.
    EXPECT_EQ(RunBench("").code, 2);
    EXPECT_EQ(RunBench("run").code, 2);
    // Usage checked after parsing (#33, WEAK: these exited 1).
    EXPECT_EQ(RunBench("list I " + BenchData::Get().Data()).code, 2);  // no --profile
    EXPECT_EQ(RunBench("list I --profile smoke").code, 2);             // no --pack
    EXPECT_EQ(RunBench("list I --profile smoke --rows no-such-row" + BenchData::Get().Data()).code,
              2);
    EXPECT_EQ(RunBench("submit --name x --method a.yaml --predictions p --profile smoke" +
                       BenchData::Get().Data() + " --results " + (d / "r").string())
                  .code,
              2);
    EXPECT_FALSE(fs::exists(d / "r"));
    const RunResult bad_table = RunBench("list IX --profile smoke" + BenchData::Get().Data());
    EXPECT_EQ(bad_table.code, 1);
    EXPECT_NE(bad_table.output.find("no table 'IX'"), std::string::npos);
}

}  // namespace
}  // namespace occ::test
