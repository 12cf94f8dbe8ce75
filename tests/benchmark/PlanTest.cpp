// Rows -> runs: resolution, epoch scaling, run-id dedup and change detection, and strict table and
// profile files.
#include <gtest/gtest.h>

#include <map>

#include "Plan.hpp"
#include "Spec.hpp"
#include "TestUtil.hpp"
#include "YamlUtil.hpp"
#include "occ/io/Files.hpp"

namespace occ::bench {
namespace {

// Rows by key, each row's first seed (the profile's seeds come in order).
std::map<std::string, PlannedRow> ByKey(const std::vector<PlannedRow>& rows) {
    std::map<std::string, PlannedRow> m;
    for (const PlannedRow& r : rows) m.emplace(r.key, r);
    return m;
}

YAML::Node MethodOf(const PlannedRow& r) { return yaml::LoadText(r.config_yaml, r.key)["method"]; }

TEST(Plan, IdenticalRowsAcrossTablesShareOneRun) {
    // cpu-small runs every row with seeds 1, 2 and 3.
    const auto rows = PlanRows(LoadProfile("cpu-small"), LoadTables(), "occnl-v1-test");
    EXPECT_EQ(rows.size(), 3u * 62u);
    EXPECT_EQ(DistinctRuns(rows).size(), 3u * 56u);
    std::map<std::string, PlannedRow> k;
    for (const PlannedRow& r : rows) k.emplace(r.IndexKey(), r);
    for (const char* seed : {"/seed-1", "/seed-2", "/seed-3"}) {
        const auto at = [&](const std::string& key) { return k.at(key + seed).run_id; };
        // The paper's "Ours at 70 %" is in five tables.
        const std::string ours70 = at("II/asym-70/dpr-occ");
        for (const char* key : {"IV/ew-12", "V/asym-70/linear", "VI/both", "VII/pll-nl-sntd"})
            EXPECT_EQ(at(key), ours70) << key << seed;
        EXPECT_EQ(at("V/asym-50/linear"), at("II/asym-50/dpr-occ"));
        EXPECT_EQ(at("VII/standard"), at("I/asym-70"));
        // Different rows differ.
        EXPECT_NE(at("IV/ew-14"), ours70);
        EXPECT_NE(at("II/asym-50/agce"), at("II/asym-70/agce"));
        EXPECT_NE(at("VI/pred"), ours70);
    }
    // Each seed is its own run, its seed in its configuration.
    EXPECT_NE(k.at("I/asym-0/seed-1").run_id, k.at("I/asym-0/seed-2").run_id);
    EXPECT_EQ(yaml::LoadText(k.at("I/asym-0/seed-3").config_yaml, "t")["train"]["seed"].as<int>(),
              3);
    // A profile without seeds runs its configuration's own seed once: the same run as seed 1
    // (a results directory made before seeds keeps its runs).
    Profile one = LoadProfile("cpu-small");
    one.seeds.clear();
    const auto single = PlanRows(one, LoadTables(), "occnl-v1-test");
    EXPECT_EQ(single.size(), 62u);
    EXPECT_EQ(ByKey(single).at("I/asym-0").run_id, k.at("I/asym-0/seed-1").run_id);
    EXPECT_EQ(ByKey(single).at("I/asym-0").Label(), "I/asym-0");
    EXPECT_EQ(k.at("I/asym-0/seed-2").Label(), "I/asym-0/seed-2");
}

TEST(Plan, RowsResolveToCompleteConfigurationsWithEpochsScaled) {
    const auto k = ByKey(PlanRows(LoadProfile("cpu-small"), LoadTables(), "p"));
    const PlannedRow& ew6 = k.at("IV/ew-6");
    EXPECT_EQ(MethodOf(ew6)["name"].as<std::string>(), "dpr-occ");
    EXPECT_EQ(MethodOf(ew6)["warmup_epochs"].as<int>(), 12);  // 6 paper epochs x 2
    EXPECT_EQ(MethodOf(k.at("II/asym-90/dpr-occ"))["warmup_epochs"].as<int>(), 24);
    // Every default of the method is written out, and the variant is the row's.
    EXPECT_EQ(MethodOf(ew6)["k_start"].as<int>(), 9);
    EXPECT_EQ(yaml::LoadText(ew6.config_yaml, "")["data"]["train_variant"].as<std::string>(),
              "asym-70");
    EXPECT_EQ(MethodOf(k.at("V/asym-70/fixed-2"))["k_fixed"].as<int>(), 2);
    EXPECT_EQ(MethodOf(k.at("V/asym-70/fixed-2"))["k_schedule"].as<std::string>(), "fixed");
    EXPECT_EQ(MethodOf(k.at("II/asym-50/agce"))["q"].as<double>(), 1.5);
    // The profile's overrides reach the configuration.
    EXPECT_EQ(yaml::LoadText(ew6.config_yaml, "")["train"]["validate_every"].as<int>(), 0);
    EXPECT_EQ(yaml::LoadText(ew6.config_yaml, "")["train"]["epochs"].as<int>(), 40);
    // The smoke profile's scale 0.1 rounds 12 to 1 (never below 1).
    const auto s = ByKey(PlanRows(LoadProfile("smoke"), SelectTables({"IV"}), "p"));
    EXPECT_EQ(MethodOf(s.at("IV/ew-12"))["warmup_epochs"].as<int>(), 1);
    EXPECT_EQ(MethodOf(s.at("IV/ew-6"))["warmup_epochs"].as<int>(), 1);
    EXPECT_EQ(MethodOf(s.at("IV/ew-18"))["warmup_epochs"].as<int>(), 2);
}

// Issue #28: epoch_scale scales every epoch-valued key, so that cpu-small's robust stage has the
// paper's proportions (before, only E_w was scaled: K sat at its floor for 12 of 16 robust epochs
// and 9 of them ran at the low lr).
TEST(Plan, TheCpuSmallScheduleIsThePapersAtTwiceItsEpochs) {
    const Profile p = LoadProfile("cpu-small");
    const auto k = ByKey(PlanRows(p, LoadTables(), "p"));
    const YAML::Node c = yaml::LoadText(k.at("II/asym-90/dpr-occ").config_yaml, "c");
    EXPECT_EQ(c["train"]["epochs"].as<int>(), 40);
    // The paper's lr drops for its last 3 of 20 epochs (from 18): here the last 6 of 40.
    EXPECT_EQ(c["train"]["lr_steps"].as<std::vector<int>>(), (std::vector<int>{35}));
    EXPECT_NEAR(c["train"]["ema_horizon_epochs"].as<double>(), 8.3334, 1e-9);
    EXPECT_EQ(c["method"]["warmup_epochs"].as<int>(), 24);
    EXPECT_DOUBLE_EQ(c["method"]["gamma"].as<double>(), 1.0);
    EXPECT_NEAR(c["method"]["proto_horizon_epochs"].as<double>(), 0.83334, 1e-9);
    // The baselines get the same schedule (not their method keys).
    const YAML::Node agce = yaml::LoadText(k.at("II/asym-90/agce").config_yaml, "c");
    EXPECT_EQ(agce["train"]["lr_steps"].as<std::vector<int>>(), (std::vector<int>{35}));
    // What was scaled is said.
    const std::string said = ScaledSummary(p);
    for (const char* part :
         {"epoch_scale 2", "train.epochs 20 -> 40", "train.lr_steps [18] -> [35]",
          "dpr-occ.warmup_epochs 12 -> 24", "dpr-occ.gamma 2 -> 1"})
        EXPECT_NE(said.find(part), std::string::npos) << part << " in " << said;
    // cpu-methods.yaml, which the demo and methods_asym90.sh run directly, is the same schedule.
    const YAML::Node own = yaml::LoadText(
        io::ReadText(std::string(OCCNL_SOURCE_DIR_FOR_TESTS) + "/trainer/configs/cpu-methods.yaml"),
        "cpu-methods");
    EXPECT_EQ(own["train"]["epochs"].as<int>(), 40);
    EXPECT_EQ(own["train"]["lr_steps"].as<std::vector<int>>(), (std::vector<int>{35}));
    EXPECT_EQ(own["train"]["ema_horizon_epochs"].as<double>(),
              c["train"]["ema_horizon_epochs"].as<double>());
    for (const char* key : {"warmup_epochs", "gamma", "proto_horizon_epochs"})
        EXPECT_EQ(own["method"][key].as<double>(), c["method"][key].as<double>()) << key;
    // The rules, each on its own.
    EXPECT_EQ(ScaleEpochValue("12", EpochRule::kCount, 0.1, "w"), 1.0);
    EXPECT_EQ(ScaleEpochValue("0", EpochRule::kCount, 2, "w"), 0.0);
    EXPECT_EQ(ScaleEpochValue("2", EpochRule::kPerEpoch, 4, "w"), 0.5);
    EXPECT_EQ(ScaleEpochValue("18", EpochRule::kFromEpoch, 2, "w"), 35.0);
    EXPECT_EQ(ScaleEpochValue("18", EpochRule::kFromEpoch, 1, "w"), 18.0);
    EXPECT_EQ(ScaleEpochValue("1.5", EpochRule::kHorizon, 2, "w"), 3.0);
}

// Issue #33 (9): a value out of range is refused before scaling, not rounded into range.
TEST(Plan, EpochValuesOutOfRangeAreRefusedBeforeScaling) {
    for (const char* bad : {"-5", "1e300", "99999999999999999999", "nan", "inf", "3x", ""}) {
        const std::string e = test::ErrorOf(
            [&] { ScaleEpochValue(bad, EpochRule::kCount, 2.0, "m.yaml: method.warmup_epochs"); });
        EXPECT_NE(e.find("m.yaml: method.warmup_epochs"), std::string::npos) << bad << ": " << e;
        EXPECT_NE(e.find("not a number of epochs"), std::string::npos) << bad << ": " << e;
    }
    train::MethodParams row;
    row.where = "t.yaml: row x.overrides";
    row.Set("warmup_epochs", "-5");
    const std::string e = test::ErrorOf([&] {
        ResolveConfig(LoadProfile("cpu-small"), "asym-70", "dpr-occ", row, "t.yaml: row x");
    });
    EXPECT_NE(e.find("warmup_epochs: '-5' is not a number of epochs"), std::string::npos) << e;
}

TEST(Plan, TheRunIdFollowsTheConfigurationThePackAndTheDevice) {
    const std::string cfg = "a: 1\n";
    const std::string id = RunId(cfg, "pack-a", "cpu");
    EXPECT_EQ(id.size(), 16u);
    EXPECT_EQ(RunId(cfg, "pack-a", "cpu"), id);
    EXPECT_NE(RunId("a: 2\n", "pack-a", "cpu"), id);
    EXPECT_NE(RunId(cfg, "pack-b", "cpu"), id);
    EXPECT_NE(RunId(cfg, "pack-a", "cuda"), id);
    EXPECT_NE(RunId(cfg, "pack-a", "cpu", "# plugin 00\n"), id);
    const auto a = PlanRows(LoadProfile("cpu-small"), SelectTables({"I"}), "pack-a");
    const auto b = PlanRows(LoadProfile("cpu-small"), SelectTables({"I"}), "pack-b");
    EXPECT_NE(a[0].run_id, b[0].run_id);
}

TEST(Plan, SelectingTablesByNumeralOrName) {
    EXPECT_EQ(SelectTables({"all"}).size(), 7u);
    const auto t = SelectTables({"table3", "I"});
    ASSERT_EQ(t.size(), 2u);
    EXPECT_EQ(t[0].table, "I");
    EXPECT_EQ(t[1].table, "III");
    EXPECT_NE(test::ErrorOf([] { SelectTables({"VIII"}); }).find("no table 'VIII'"),
              std::string::npos);
}

TEST(Plan, BadTablesAndProfilesAreErrorsNamingTheFileAndKey) {
    test::TempDir d;
    test::WriteText(
        d / "t.yaml",
        "table: II\ntitle: t\nlayout: summary\ncolumns: [m]\nrows:\n"
        "  - {id: a, cells: [x], variant: asym-50, method: agce, overrides: {qq: 1}}\n");
    const TableSpec t = LoadTable(d / "t.yaml");
    const std::string e = test::ErrorOf([&] { PlanRows(LoadProfile("smoke"), {t}, "p"); });
    EXPECT_NE(e.find("t.yaml: row a"), std::string::npos) << e;
    EXPECT_NE(e.find("qq"), std::string::npos) << e;
    test::WriteText(d / "u.yaml", "table: II\ntitle: t\nlayout: wide\ncolumns: [m]\nrows: []\n");
    EXPECT_NE(test::ErrorOf([&] { LoadTable(d / "u.yaml"); }).find("layout: 'wide'"),
              std::string::npos);
    test::WriteText(d / "v.yaml",
                    "table: II\ntitle: t\nlayout: summary\ncolumns: [m]\nrows:\n"
                    "  - {id: a, cells: [x], variant: asym-50, method: agce, colour: red}\n");
    EXPECT_NE(test::ErrorOf([&] { LoadTable(d / "v.yaml"); }).find("unknown key 'colour'"),
              std::string::npos);
    test::WriteText(d / "p.yaml", "name: p\ntrainer_config: tiny-cpu.yaml\nepochscale: 2\n");
    EXPECT_NE(test::ErrorOf([&] {
                  LoadProfile((d / "p.yaml").string());
              }).find("unknown key 'epochscale'"),
              std::string::npos);
    test::WriteText(d / "q.yaml",
                    "name: q\ntrainer_config: tiny-cpu.yaml\noverrides: {data: "
                    "{max_valid_frames: 2}}\n");
    EXPECT_NE(test::ErrorOf([&] {
                  LoadProfile((d / "q.yaml").string());
              }).find("every valid frame is scored"),
              std::string::npos);
    EXPECT_NE(test::ErrorOf([] {
                  LoadProfile("nonesuch");
              }).find("profiles: cpu-camera, cpu-small, paper, smoke, smoke-camera"),
              std::string::npos);
    // Seeds: a non-empty list of distinct non-negative integers.
    for (const auto& [seeds, what] : std::vector<std::pair<std::string, std::string>>{
             {"[1, 2, 1]", "seeds[2]: seed 1 repeats"},
             {"[1, -2]", "seeds[1]: '-2' is not a non-negative integer"},
             {"[1, two]", "seeds[1]: 'two' is not a non-negative integer"},
             {"[]", "seeds must be a non-empty list"},
             {"3", "seeds must be a non-empty list"}}) {
        test::WriteText(d / "s.yaml",
                        "name: s\ntrainer_config: tiny-cpu.yaml\nseeds: " + seeds + "\n");
        const std::string err = test::ErrorOf([&] { LoadProfile((d / "s.yaml").string()); });
        EXPECT_NE(err.find("s.yaml: " + what), std::string::npos) << seeds << ": " << err;
    }
    test::WriteText(d / "w.yaml",
                    "table: II\ntitle: t\nlayout: summary\ncolumns: [m]\nrows:\n"
                    "  - {id: a, cells: [x], variant: asym-50, method: agce, seeds: [4, 4]}\n");
    EXPECT_NE(test::ErrorOf([&] { LoadTable(d / "w.yaml"); }).find("rows[0]: seeds[1]: seed 4"),
              std::string::npos);
    // A row's own seeds win over the profile's.
    test::WriteText(d / "x.yaml",
                    "table: II\ntitle: t\nlayout: summary\ncolumns: [m]\nrows:\n"
                    "  - {id: a, cells: [x], variant: asym-50, method: agce, seeds: [7]}\n");
    const auto own = PlanRows(LoadProfile("cpu-small"), {LoadTable(d / "x.yaml")}, "p");
    ASSERT_EQ(own.size(), 1u);
    EXPECT_EQ(own[0].seed, 7u);
    EXPECT_EQ(own[0].Label(), "II/a");
}

}  // namespace
}  // namespace occ::bench
