// occnl-bench submit without plugins: a method YAML and a prediction set are scored on the six
// leaderboard settings and rendered (the HTML page read back from a real headless Chromium);
// broken submissions are refused with clear errors and leave no entry.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include "BenchFixture.hpp"
#include "Leaderboard.hpp"
#include "Plan.hpp"
#include "Runs.hpp"
#include "Spec.hpp"
#include "methods/PluginLoader.hpp"

namespace occ::test {
namespace {

// The rendered DOM of a local page in headless Chromium (its own script builds the rows).
std::string DumpDom(const fs::path& html) {
    for (const char* browser : {"chromium-headless-shell", "chromium"}) {
        const RunResult which = RunProgram("command -v", browser);
        if (which.code != 0) continue;
        const RunResult r = RunProgram(browser, "--no-sandbox --disable-gpu --dump-dom file://" +
                                                    fs::absolute(html).string() + " 2>/dev/null");
        return r.output;
    }
    ADD_FAILURE() << "no headless Chromium: install chromium-headless-shell (scripts/setup.sh)";
    return "";
}

// A prediction set of the pack's own refined labels of 08 (raw ids), one folder per setting.
bool OraclePredictions(const fs::path& scratch, const fs::path& out) {
    const RunResult exported =
        RunTool("pack export " + BenchData::Get().Pack().string() + " " +
                (scratch / "export").string() + " --variant refined --sequences 08");
    EXPECT_EQ(exported.code, 0) << exported.output;
    if (exported.code != 0) return false;
    for (const char* s :
         {"asym-50", "asym-70", "asym-90", "trail-mild", "trail-moderate", "trail-severe"}) {
        fs::create_directories(out / s / "sequences" / "08");
        fs::copy(scratch / "export/sequences/08/voxels", out / s / "sequences/08/predictions");
    }
    return true;
}

// A leaderboard entry whose six settings each have the given per-seed mIoU values (IoU 50).
nlohmann::json EntryWithSeeds(const std::string& name, const std::vector<double>& miou) {
    nlohmann::json settings = nlohmann::json::object();
    for (const char* s :
         {"asym-50", "asym-70", "asym-90", "trail-mild", "trail-moderate", "trail-severe"}) {
        nlohmann::json seeds = nlohmann::json::array();
        double sum = 0;
        for (std::size_t i = 0; i < miou.size(); ++i) {
            seeds.push_back({{"seed", i + 1}, {"iou", 50.0}, {"miou", miou[i]}, {"run_id", "r"}});
            sum += miou[i];
        }
        settings[s] = {{"iou", 50.0},
                       {"miou", sum / static_cast<double>(miou.size())},
                       {"classes", nlohmann::json::object()},
                       {"seeds", seeds},
                       {"iou_half_width", nullptr},
                       {"miou_half_width", nullptr}};
    }
    return {{"format", "occnl-leaderboard-entry"},
            {"name", name},
            {"kind", "method"},
            {"profile", "smoke"},
            {"pack_id", "p"},
            {"tool", {{"version", "v"}, {"commit", "c"}}},
            {"device", "cpu"},
            {"submitted", "now"},
            {"settings", settings}};
}

TEST(Leaderboard, RanksByTheMeanAndTiesRowsWhoseIntervalsOverlap) {
    TempDir d;
    const fs::path results = d / "results";
    bench::OpenResults(results, bench::LoadProfile("smoke"), true, {});
    fs::create_directories(results / "leaderboard/entries");
    // Over 3 seeds the mean over the settings is each seed's value: a 20 21 22 (mean 21,
    // sd 1, t(0.975, 2) = 4.303, interval 21 -+ 2.48), b 19 20 21 (20 -+ 2.48: overlaps a),
    // c 10 10.5 11 (10.5 -+ 1.24: below both).
    for (const auto& [name, v] : std::vector<std::pair<std::string, std::vector<double>>>{
             {"a", {20, 21, 22}}, {"b", {19, 20, 21}}, {"c", {10, 10.5, 11}}})
        WriteText(results / "leaderboard/entries" / (name + ".json"),
                  EntryWithSeeds(name, v).dump());
    bench::RenderLeaderboard(results);
    const std::string md = io::ReadText(results / "leaderboard/leaderboard.md");
    EXPECT_NE(md.find("| =1 | a | method | 21.00 ± 2.48 (3 seeds) |"), std::string::npos) << md;
    EXPECT_NE(md.find("| =1 | b | method | 20.00 ± 2.48 (3 seeds) |"), std::string::npos) << md;
    EXPECT_NE(md.find("| 3 | c | method | 10.50 ± 1.24 (3 seeds) |"), std::string::npos) << md;
    EXPECT_LT(md.find("| a |"), md.find("| b |"));
    // With one seed there is no interval: ranks follow the means alone.
    for (const auto& [name, v] : std::vector<std::pair<std::string, std::vector<double>>>{
             {"a", {21}}, {"b", {20}}, {"c", {10.5}}})
        WriteText(results / "leaderboard/entries" / (name + ".json"),
                  EntryWithSeeds(name, v).dump());
    bench::RenderLeaderboard(results);
    const std::string one = io::ReadText(results / "leaderboard/leaderboard.md");
    EXPECT_NE(one.find("| 1 | a | method | 21.00 |"), std::string::npos) << one;
    EXPECT_NE(one.find("| 2 | b | method | 20.00 |"), std::string::npos) << one;
}

// Issue #33, case 6: a plugin controls the device text of its log, and so of its entry. In the
// page's script data "<!--" would keep the data element from ever ending (an empty table), and in
// the Markdown page it would start a comment.
TEST(Leaderboard, HostileTextsReachNeitherThePagesScriptDataNorTheMarkdownRaw) {
    TempDir d;
    const fs::path results = d / "results";
    bench::OpenResults(results, bench::LoadProfile("smoke"), true, {});
    fs::create_directories(results / "leaderboard/entries");
    nlohmann::json hostile = EntryWithSeeds("hostile", {30});
    hostile["device"] = "cpu <!--<script> | x </script><b>";
    WriteText(results / "leaderboard/entries/hostile.json", hostile.dump());
    WriteText(results / "leaderboard/entries/plain.json", EntryWithSeeds("plain", {20}).dump());
    bench::RenderLeaderboard(results);
    const std::string html = io::ReadText(results / "leaderboard/leaderboard.html");
    const std::size_t data = html.find("<script id=\"data\"");
    ASSERT_NE(data, std::string::npos);
    const std::size_t open_end = html.find('>', data) + 1;
    const std::size_t close = html.find("</script>", open_end);
    const std::string payload = html.substr(open_end, close - open_end);
    EXPECT_EQ(payload.find('<'), std::string::npos) << payload;
    // Both rows are built by the page in a real browser, and the text shows as it was written.
    const std::string dom = DumpDom(results / "leaderboard/leaderboard.html");
    EXPECT_NE(dom.find("data-name=\"hostile\""), std::string::npos) << dom;
    EXPECT_NE(dom.find("data-name=\"plain\""), std::string::npos) << dom;
    EXPECT_NE(dom.find("cpu &lt;!--&lt;script&gt; | x &lt;/script&gt;&lt;b&gt;"), std::string::npos)
        << dom;
    const std::string md = io::ReadText(results / "leaderboard/leaderboard.md");
    EXPECT_EQ(md.find("<!--"), std::string::npos) << md;
    EXPECT_NE(md.find("cpu &lt;!--&lt;script&gt; \\| x &lt;/script&gt;&lt;b&gt;"),
              std::string::npos)
        << md;
}

std::string Submit(const fs::path& profile, const fs::path& results, const std::string& what) {
    return " --profile " + profile.string() + BenchData::Get().Data() + " --results " +
           results.string() + " " + what;
}

std::size_t Entries(const fs::path& results) {
    std::size_t n = 0;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(results / "leaderboard" / "entries", ec)) {
        (void)e;
        ++n;
    }
    return n;
}

TEST(Leaderboard, AMethodYamlAndAPredictionSetAreScoredAndRendered) {
    TempDir d;
    const fs::path profile = SmokeProfile(d.path(), "lb");
    const fs::path results = d / "results";
    WriteText(d / "m.yaml", "description: AGCE with q = 1.2\nmethod: {name: agce, q: 1.2}\n");
    const RunResult m = RunBench("submit --name agce-q12 --author test --method " +
                                 (d / "m.yaml").string() + Submit(profile, results, ""));
    ASSERT_EQ(m.code, 0) << m.output;
    const nlohmann::json e = ReadJson(results / "leaderboard/entries/agce-q12.json");
    EXPECT_EQ(e.at("kind"), "method");
    EXPECT_EQ(e.at("profile"), "lb");
    EXPECT_EQ(e.at("pack_id"), bench::PackId(BenchData::Get().Pack()));
    EXPECT_EQ(e.at("settings").size(), 6u);
    for (const char* s :
         {"asym-50", "asym-70", "asym-90", "trail-mild", "trail-moderate", "trail-severe"}) {
        ASSERT_TRUE(e.at("settings").contains(s)) << s;
        ASSERT_EQ(e.at("settings").at(s).at("seeds").size(), 1u) << s;  // the profile's one seed
        EXPECT_EQ(
            e.at("settings").at(s).at("seeds")[0].at("config_sha256").get<std::string>().size(),
            64u);
    }
    // The resolved configuration of a run has the submitted key.
    const std::string run = e.at("settings").at("asym-90").at("seeds")[0].at("run_id");
    EXPECT_NE(io::ReadText(results / "runs" / run / "config.yaml").find("q: 1.2"),
              std::string::npos);

    // Predictions: the pack's own refined labels of 08, as raw ids, for every setting.
    ASSERT_TRUE(OraclePredictions(d.path(), d / "pred"));
    const RunResult p = RunBench("submit --name oracle --predictions " + (d / "pred").string() +
                                 Submit(profile, results, ""));
    ASSERT_EQ(p.code, 0) << p.output;
    const nlohmann::json o = ReadJson(results / "leaderboard/entries/oracle.json");
    EXPECT_EQ(o.at("kind"), "predictions");
    EXPECT_DOUBLE_EQ(o.at("settings").at("asym-90").at("iou").get<double>(), 100.0);

    const std::string md = io::ReadText(results / "leaderboard/leaderboard.md");
    EXPECT_NE(md.find("| 1 | oracle | predictions | "), std::string::npos) << md;
    EXPECT_NE(md.find("| 2 | agce-q12 | method | "), std::string::npos) << md;
    EXPECT_NE(md.find("DPR-Occ (paper)"), std::string::npos);
    const std::string dom = DumpDom(results / "leaderboard/leaderboard.html");
    EXPECT_NE(dom.find("<tr class=\"submission\" data-name=\"oracle\">"), std::string::npos) << dom;
    EXPECT_NE(dom.find("<tr class=\"submission\" data-name=\"agce-q12\">"), std::string::npos);
    EXPECT_NE(dom.find("data-name=\"DPR-Occ (paper)\""), std::string::npos);
    // Sorted by mean mIoU: the oracle's row comes first.
    EXPECT_LT(dom.find("data-name=\"oracle\""), dom.find("data-name=\"agce-q12\""));
    // An entry is never replaced.
    const RunResult again = RunBench("submit --name oracle --predictions " + (d / "pred").string() +
                                     Submit(profile, results, ""));
    EXPECT_EQ(again.code, 1);
    EXPECT_NE(again.output.find("has this entry already"), std::string::npos) << again.output;
}

TEST(Leaderboard, BrokenSubmissionsAreRefusedAndLeaveNoEntry) {
    TempDir d;
    const fs::path profile = SmokeProfile(d.path(), "lb");
    const fs::path results = d / "results";
    // 1. A method key the method does not have.
    WriteText(d / "bad.yaml", "method: {name: agce, qq: 1.2}\n");
    const RunResult key = RunBench("submit --name bad --method " + (d / "bad.yaml").string() +
                                   Submit(profile, results, ""));
    EXPECT_EQ(key.code, 1);
    EXPECT_NE(key.output.find("bad.yaml"), std::string::npos) << key.output;
    EXPECT_NE(key.output.find("qq"), std::string::npos) << key.output;
    // 2. An unknown method.
    WriteText(d / "unknown.yaml", "method: {name: gce}\n");
    const RunResult unknown =
        RunBench("submit --name unknown --method " + (d / "unknown.yaml").string() +
                 Submit(profile, results, ""));
    EXPECT_EQ(unknown.code, 1);
    EXPECT_NE(unknown.output.find("'gce' is not a known method"), std::string::npos)
        << unknown.output;
    // 3. Predictions with a frame missing in one setting and a folder that is no setting.
    ASSERT_TRUE(OraclePredictions(d.path(), d / "pred"));
    fs::remove(d / "pred/asym-70/sequences/08/predictions/000010.label");
    const RunResult missing = RunBench("submit --name holes --predictions " +
                                       (d / "pred").string() + Submit(profile, results, ""));
    EXPECT_EQ(missing.code, 1);
    EXPECT_NE(missing.output.find("asym-70: "), std::string::npos) << missing.output;
    EXPECT_NE(missing.output.find("08/predictions/000010.label: missing"), std::string::npos)
        << missing.output;
    fs::create_directories(d / "pred" / "asym-60");
    const RunResult extra = RunBench("submit --name extra --predictions " + (d / "pred").string() +
                                     Submit(profile, results, ""));
    EXPECT_EQ(extra.code, 1);
    EXPECT_NE(extra.output.find("asym-60: not a leaderboard setting"), std::string::npos)
        << extra.output;
    // #33 case 8: a prediction folder linked to the dataset's own voxels scored 72.6 mIoU and was
    // added; links one level down passed too. No link anywhere, at any depth, and no FIFO.
    fs::remove_all(d / "pred" / "asym-60");
    const fs::path frames = d / "pred/asym-70/sequences/08/predictions";
    fs::copy_file(d / "pred/asym-50/sequences/08/predictions/000010.label",
                  frames / "000010.label");
    const auto refused = [&](const fs::path& pred, const std::string& want) {
        const RunResult r = RunBench("submit --name linked --predictions " + pred.string() +
                                     Submit(profile, results, ""));
        EXPECT_EQ(r.code, 1) << r.output;
        EXPECT_NE(r.output.find(want), std::string::npos) << r.output;
        EXPECT_FALSE(fs::exists(results / "leaderboard/entries/linked.json"));
    };
    fs::create_directory_symlink(d / "pred", d / "pred-link");
    refused(d / "pred-link", "pred-link: a link (submissions hold their own files)");
    const fs::path moved = d / "moved-predictions";
    fs::rename(frames, moved);
    fs::create_directory_symlink(moved, frames);
    refused(d / "pred",
            "asym-70/sequences/08/predictions: a link (submissions hold their own files)");
    fs::remove(frames);
    fs::rename(moved, frames);
    fs::rename(frames / "000010.label", moved);
    fs::create_symlink(moved, frames / "000010.label");
    refused(d / "pred", "predictions/000010.label: a link");
    fs::remove(frames / "000010.label");
    ASSERT_EQ(::mkfifo((frames / "000010.label").c_str(), 0644), 0);
    refused(d / "pred", "predictions/000010.label: not a regular file (a FIFO, socket or device)");
    fs::remove(frames / "000010.label");
    fs::rename(moved, frames / "000010.label");
    // #33 case 10: an unreadable entry made a submit fail with an unnamed JSON error after it had
    // written its own entry (a retry then said the entry existed). Now it is refused before any
    // run.
    fs::create_directories(results / "leaderboard/entries");
    WriteText(results / "leaderboard/entries/broken.json", "{\"name\": \"broken\", ");
    for (int attempt = 0; attempt < 2; ++attempt) {
        const RunResult r = RunBench("submit --name good --predictions " + (d / "pred").string() +
                                     Submit(profile, results, ""));
        EXPECT_EQ(r.code, 1) << r.output;
        EXPECT_NE(r.output.find("entries/broken.json: not a leaderboard entry ("),
                  std::string::npos)
            << r.output;
        EXPECT_EQ(r.output.find("has this entry already"), std::string::npos) << r.output;
        EXPECT_FALSE(fs::exists(results / "leaderboard/entries/good.json"));
    }
    fs::remove(results / "leaderboard/entries/broken.json");
    // 4. Not a plugin; a plugin without --sandbox or --yes; plugins built for another ABI or
    // OccNL version (plain C: the check happens before any method code runs).
    WriteText(d / "fake.so", "not a library");
    const RunResult fake = RunBench("submit --name fake --plugin " + (d / "fake.so").string() +
                                    " --method-name gce --yes" + Submit(profile, results, ""));
    EXPECT_EQ(fake.code, 1);
    EXPECT_NE(fake.output.find("cannot load the plugin"), std::string::npos) << fake.output;
    const RunResult unsafe = RunBench("submit --name unsafe --plugin " + (d / "fake.so").string() +
                                      " --method-name gce" + Submit(profile, results, ""));
    EXPECT_EQ(unsafe.code, 1);
    EXPECT_NE(unsafe.output.find("a plugin is code"), std::string::npos) << unsafe.output;
    EXPECT_NE(unsafe.output.find("without --yes"), std::string::npos) << unsafe.output;
    for (const auto& [name, info] :
         {std::pair<std::string, std::string>{"abi", "99, \"0.1.0\", \"1.13.0\""},
          {"version", std::to_string(OCCNL_METHOD_PLUGIN_ABI) + ", \"0.0.1\", \"1.13.0\""}}) {
        WriteText(d / (name + ".c"),
                  "struct Info { int abi; const char* occnl; const char* torch; const char* d; "
                  "void (*r)(void); };\nstatic void r(void) {}\n"
                  "static const struct Info info = {" +
                      info +
                      ", \"x\", r};\n"
                      "const struct Info* occnl_method_plugin_v1(void) { return &info; }\n");
        const RunResult cc = RunProgram("cc", "-shared -fPIC -o " + (d / (name + ".so")).string() +
                                                  " " + (d / (name + ".c")).string());
        ASSERT_EQ(cc.code, 0) << cc.output;
        const RunResult r =
            RunBench("submit --name " + name + " --plugin " + (d / (name + ".so")).string() +
                     " --method-name gce --yes" + Submit(profile, results, ""));
        EXPECT_EQ(r.code, 1);
        EXPECT_NE(r.output.find(name == "abi" ? "built for the method plugin ABI 99"
                                              : "built against OccNL 0.0.1"),
                  std::string::npos)
            << r.output;
    }
    EXPECT_EQ(Entries(results), 0u);
}

}  // namespace
}  // namespace occ::test
