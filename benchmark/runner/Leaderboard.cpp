#include "Leaderboard.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>

#include "Plan.hpp"
#include "Report.hpp"
#include "Runs.hpp"
#include "Spec.hpp"
#include "Stats.hpp"
#include "Util.hpp"
#include "YamlUtil.hpp"
#include "methods/MethodYaml.hpp"
#include "occ/core/Error.hpp"
#include "occ/core/Sha256.hpp"
#include "occ/core/Version.hpp"
#include "occ/eval/Evaluator.hpp"
#include "occ/io/ClassTableIo.hpp"
#include "occ/io/Files.hpp"
#include "occ/pack/Pack.hpp"

namespace occ::bench {

using json = nlohmann::json;

namespace {

const std::vector<std::pair<std::string, std::string>> kInTree = {{"base", "base (L_base)"},
                                                                  {"agce", "AGCE"},
                                                                  {"anl", "ANL"},
                                                                  {"jal", "JAL"},
                                                                  {"vbl", "VBL"},
                                                                  {"sntd", "SNTD"},
                                                                  {"dpr-occ", "DPR-Occ"}};

std::string FileSha256(const fs::path& path) {
    const std::vector<std::uint8_t> bytes = io::ReadBytes(path);
    Sha256 h;
    h.Update(bytes.data(), bytes.size());
    return h.HexDigest();
}

json Numbers(double iou, double miou, const std::array<double, 20>& classes) {
    json c = json::object();
    for (int k = 1; k < 20; ++k)
        if (std::isfinite(classes[static_cast<std::size_t>(k)]))
            c[eval::OfficialClassName(io::DefaultClassTable(), k)] =
                classes[static_cast<std::size_t>(k)];
    return {{"iou", iou}, {"miou", miou}, {"classes", c}};
}

// A setting's numbers over its seeds: the means (iou, miou, classes), each seed's own numbers,
// and the t-intervals' half-widths (null with one seed).
json SeedSet(const std::vector<RunResult>& runs) {
    std::vector<std::uint64_t> ids;
    std::vector<RowSample> samples;
    json seeds = json::array();
    for (const RunResult& r : runs) {
        RowSample x;
        x.iou = r.iou;
        x.miou = r.miou;
        for (std::size_t c = 0; c < 20; ++c) x.classes[c] = r.classes[c];
        samples.push_back(x);
        ids.push_back(r.seed);
        seeds.push_back({{"seed", r.seed}, {"iou", r.iou}, {"miou", r.miou}, {"run_id", r.run_id}});
    }
    const RowNumbers n = Summarize(std::move(ids), std::move(samples), true);
    json out = Numbers(n.iou, n.miou, n.classes);
    out["seeds"] = seeds;
    out["iou_half_width"] = n.iou_ci.has_interval ? json(n.iou_ci.half_width) : json(nullptr);
    out["miou_half_width"] = n.miou_ci.has_interval ? json(n.miou_ci.half_width) : json(nullptr);
    return out;
}

// The method section of a submission YAML: {method: {name: ..., keys...}, description: ...}.
std::pair<std::string, train::MethodParams> ReadMethodYaml(const fs::path& path,
                                                           std::string& description) {
    const std::string what = path.string();
    const YAML::Node root = yaml::LoadFile(path);
    yaml::OnlyKeys(root, {"method", "description"}, what);
    description = yaml::Optional<std::string>(root, "description", what, "");
    if (!root["method"]) Fail(what, ": missing key 'method'");
    train::MethodConfig m = train::ReadMethodSection(root["method"], what + ": method");
    if (m.name.empty()) Fail(what, ": method needs a name");
    return {m.name, std::move(m.params)};
}

// Scores one prediction folder against the pack's valid labels; throws with the problems listed.
RunResult ScorePredictions(const fs::path& dir, const std::string& setting,
                           const train::TrainConfig& config, const fs::path& pack) {
    const auto gt = pack::OpenPackGroundTruth(pack, config.valid_sequences, config.valid_variant);
    try {
        const eval::EvalReport r = eval::Evaluate(*gt, dir, io::DefaultClassTable());
        RunResult out;
        out.iou = 100 * r.scores.iou_completion;
        out.miou = 100 * r.scores.iou_mean;
        for (std::size_t c = 0; c < 20; ++c) out.classes[c] = 100 * r.scores.classes[c].iou;
        return out;
    } catch (const eval::SubmissionError& e) {
        std::string lines;
        std::size_t shown = 0;
        for (const eval::SubmissionProblem& p : e.problems()) {
            if (shown++ == 5) {
                lines += Str("; and ", e.problems().size() - 5, " more");
                break;
            }
            lines += "; " + p.file + ": " + p.what;
        }
        Fail(setting, ": ", e.what(), lines);
    } catch (const std::exception& e) {
        Fail(setting, ": ", e.what());
    }
}

// The leaderboard rows of the submitted entries, sorted by file name. An entry that cannot be read
// or lacks a field is an error naming its file, before any page or entry is written.
std::vector<json> LoadEntryRows(const fs::path& entries) {
    std::vector<json> rows;
    std::error_code ec;
    if (!fs::exists(entries, ec)) return rows;
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(entries))
        if (e.path().extension() == ".json") files.push_back(e.path());
    std::sort(files.begin(), files.end());
    for (const fs::path& f : files) {
        try {
            const json e = json::parse(io::ReadUntrustedText(f, 64 << 20));
            rows.push_back(
                {{"name", e.at("name")},
                 {"group", "submission"},
                 {"kind", e.at("kind")},
                 {"provenance",
                  Str("profile ", e.at("profile").get<std::string>(), ", pack ",
                      e.at("pack_id").get<std::string>(), ", occnl ",
                      e.at("tool").at("version").get<std::string>(), " (",
                      e.at("tool").at("commit").get<std::string>(), "), ", e.value("device", ""),
                      ", ", e.at("submitted").get<std::string>())},
                 {"settings", e.at("settings")}});
        } catch (const json::exception& e) {
            Fail(f.string(), ": not a leaderboard entry (", e.what(),
                 "); repair or move it out of entries/");
        } catch (const Error& e) {
            Fail(e.what(), " (a leaderboard entry; repair or move it out of entries/)");
        }
    }
    return rows;
}

}  // namespace

namespace {

// The submission's name and kind, before anything is read.
void CheckSubmitOptions(const SubmitOptions& o) {
    if (!std::regex_match(o.name, std::regex("[A-Za-z0-9][A-Za-z0-9_-]{0,63}")))
        FailUsage("--name '", o.name, "': use letters, digits, - and _ (at most 64)");
    const int kinds = (!o.predictions.empty() ? 1 : 0) + (!o.plugin.empty() ? 1 : 0) +
                      (o.plugin.empty() && !o.method_yaml.empty() ? 1 : 0);
    if (kinds != 1)
        FailUsage(
            "a submission is one of: --method FILE, --plugin LIB --method-name NAME [--method "
            "FILE], --predictions DIR");
    if (!o.plugin.empty() && o.plugin_method.empty())
        FailUsage("--plugin needs --method-name (the plugin's method to train)");
}

// Data only: every setting's folder is checked exactly as occnl eval checks it, all before
// anything is written. Returns the entry's settings.
json ScorePredictionSet(const SubmitOptions& o, const LeaderboardSpec& spec,
                        const train::TrainConfig& base) {
    std::set<std::string> want(spec.settings.begin(), spec.settings.end());
    CheckOwnTree(o.predictions, "submissions hold their own files");
    for (const auto& e : fs::directory_iterator(o.predictions)) {
        if (want.count(e.path().filename().string()) == 0) {
            std::string list;
            for (const std::string& v : spec.settings) list += (list.empty() ? "" : ", ") + v;
            Fail(e.path().string(), ": not a leaderboard setting (settings: ", list, ")");
        }
    }
    json settings = json::object();
    std::error_code ec;
    for (const std::string& v : spec.settings) {
        const fs::path dir = o.predictions / v;
        if (!fs::is_directory(dir, ec))
            Fail(dir.string(), ": missing (one SemanticKITTI-layout folder per setting)");
        const RunResult r = ScorePredictions(dir, v, base, o.pack);
        settings[v] = SeedSet({r});
    }
    return settings;
}

// A plugin's runs: the consent, its hash in the entry and the run ids, its trainer arguments and
// sandbox, and the check that it loads and registers the method before any run starts.
void PreparePlugin(const SubmitOptions& o, const std::string& method_in_yaml, RunnerOptions& ro,
                   json& entry, std::string& extra) {
    if (!o.method_yaml.empty() && method_in_yaml != o.plugin_method)
        Fail(o.method_yaml.string(), ": method.name '", method_in_yaml, "' is not --method-name '",
             o.plugin_method, "'");
    std::printf("occnl-bench: a plugin is code: %s runs %s on this machine%s\n",
                o.sandbox ? "the sandbox" : "occnl-train", o.plugin.c_str(),
                o.sandbox ? " under bubblewrap (no network, inputs read-only, only its run "
                            "directory writable, time and file-size limits)"
                          : " with your rights");
    if (!o.sandbox && !o.trust)
        Fail("refusing to run an unsandboxed plugin without --yes (or use --sandbox)");
    const fs::path plugin = fs::absolute(o.plugin);
    const std::string sha = FileSha256(plugin);
    entry["plugin"] = {{"file", plugin.filename().string()}, {"sha256", sha}};
    extra = "# plugin " + sha + "\n";
    ro.train_args = {"--plugin", plugin.string()};
    ro.sandbox = o.sandbox;
    ro.sandbox_seconds = o.sandbox_minutes * 60;
    ro.sandbox_file_bytes = 1LL << 30;
    const CheckResult check = CheckPlugin(plugin, o.plugin_method, ro, o.results);
    if (!check.ok) Fail(o.plugin.string(), ": ", check.message);
}

// A method (a YAML of registered parts, or a plugin's) trained on every setting and seed of the
// profile through the runner. Returns the entry's settings; fills its kind, method and seeds.
json TrainSettings(const SubmitOptions& o, const Profile& profile, const LeaderboardSpec& spec,
                   const std::string& pack_id, json& entry) {
    std::string description;
    std::string method;
    train::MethodParams params;
    params.where = "--method-name";
    if (!o.method_yaml.empty())
        std::tie(method, params) = ReadMethodYaml(o.method_yaml, description);
    RunnerOptions ro;
    ro.pack = o.pack;
    ro.input = o.input;
    ro.results = o.results;
    ro.jobs = o.jobs;
    std::string extra;
    if (!o.plugin.empty()) {
        PreparePlugin(o, method, ro, entry, extra);
        method = o.plugin_method;
        entry["kind"] = o.sandbox ? "plugin (sandboxed)" : "plugin";
    } else {
        entry["kind"] = "method";
    }
    if (!description.empty()) entry["description"] = description;
    std::vector<PlannedRow> rows;
    const std::vector<std::uint64_t> seeds = SeedsOf(profile, {});
    for (const std::string& v : spec.settings) {
        for (const std::uint64_t seed : seeds) {
            PlannedRow r;
            r.table = "leaderboard";
            r.row = o.name + "/" + v;
            r.key = "leaderboard/" + r.row;
            r.variant = v;
            r.method = method;
            r.seed = seed;
            r.row_seeds = static_cast<int>(seeds.size());
            r.config_yaml =
                ResolveConfig(profile, v, method, params,
                              (o.method_yaml.empty() ? o.plugin : o.method_yaml).string(), seed,
                              o.plugin.empty());
            r.run_id = RunId(r.config_yaml, pack_id, profile.RunDevice(), extra);
            rows.push_back(std::move(r));
        }
    }
    const std::vector<std::string> failed = RunRows(profile, rows, ro);
    if (!failed.empty())
        Fail(failed.size(), " of ", rows.size(),
             " settings failed (RESULTS/runs/<run>/failed.json); the entry was not added");
    std::map<std::string, std::vector<RunResult>> per_setting;
    std::map<std::string, json> config_sha;
    for (const PlannedRow& r : rows) {
        const auto res = LoadResult(o.results, r.run_id);
        if (!res) Fail(r.Label(), ": no result");
        per_setting[r.variant].push_back(*res);
        config_sha[r.run_id] = HashText(r.config_yaml);
        entry["device"] = res->device;
    }
    json settings = json::object();
    for (auto& [v, runs] : per_setting) {
        settings[v] = SeedSet(runs);
        for (json& s : settings[v]["seeds"])
            s["config_sha256"] = config_sha.at(s.at("run_id").get<std::string>());
    }
    entry["method"] = method;
    entry["seeds"] = seeds;
    return settings;
}

}  // namespace

int Submit(const SubmitOptions& o) {
    CheckSubmitOptions(o);
    const Profile profile = LoadProfile(o.profile);
    const LeaderboardSpec spec = LoadLeaderboardSpec();
    const std::string pack_id = PackId(o.pack);
    const fs::path entries = o.results / "leaderboard" / "entries";
    std::error_code ec;
    if (fs::exists(entries / (o.name + ".json"), ec))
        Fail(o.name, ": the leaderboard has this entry already (",
             (entries / (o.name + ".json")).string(), ")");
    const train::TrainConfig base =
        train::ParseTrainConfig(profile.base_yaml, profile.source.string());
    // The results directory must be ours (or new) before anything is written into it, and its
    // entries readable: a submission that could not be shown is not run.
    OpenResults(o.results, profile, true, {o.pack, o.input});
    LoadEntryRows(entries);

    json entry = {{"format", "occnl-leaderboard-entry"},
                  {"name", o.name},
                  {"author", o.author},
                  {"profile", profile.name},
                  {"pack_id", pack_id},
                  {"tool", {{"version", Version()}, {"commit", GitCommit()}}},
                  {"submitted", UtcNow()}};
    if (!o.predictions.empty()) {
        entry["kind"] = "predictions";
        entry["settings"] = ScorePredictionSet(o, spec, base);
        entry["device"] = "n/a (predictions)";
    } else {
        entry["settings"] = TrainSettings(o, profile, spec, pack_id, entry);
    }
    io::MakeDirectories(entries);
    const fs::path mine = entries / (o.name + ".json");
    io::WriteAtomic(mine, entry.dump(1) + "\n");
    try {
        RenderLeaderboard(o.results);
    } catch (...) {
        fs::remove(mine, ec);  // ours, written just now: the entry and the pages agree
        throw;
    }
    std::printf("occnl-bench: %s added to %s/leaderboard (leaderboard.md, leaderboard.html)\n",
                o.name.c_str(), o.results.c_str());
    return 0;
}

namespace {

// The in-tree methods run under the same profile by the table rows, every seed the plan had.
void AddInTreeRows(const fs::path& results, const LeaderboardSpec& spec, const std::string& profile,
                   json& rows) {
    std::error_code ec;
    if (!fs::exists(results / "rows.json", ec)) return;
    const RowIndex index = LoadRowIndex(results);
    for (const auto& [m, label] : kInTree) {
        json s = json::object();
        for (const std::string& v : spec.settings) {
            const std::string table = spec.reference_rows.at(v).first;
            const std::string key =
                m == "base" ? (table == "II" ? "I/" + v : "") : table + "/" + v + "/" + m;
            if (key.empty()) continue;
            std::vector<RunResult> runs;
            for (const std::string& id : RowRunIds(index, key))
                if (const auto r = LoadResult(results, id)) runs.push_back(*r);
            if (!runs.empty()) s[v] = SeedSet(runs);
        }
        if (!s.empty())
            rows.push_back({{"name", label},
                            {"group", "in-tree"},
                            {"kind", "in-tree method"},
                            {"provenance", "profile " + profile + ", the tables' own runs"},
                            {"settings", s}});
    }
}

// The paper's rows: another backbone and data; shown for reference, never ranked with ours.
void AddPaperRows(const LeaderboardSpec& spec, json& rows) {
    const Reference ref = LoadPaperReference();
    const auto paper = PaperNumbers(ref);
    for (const auto& [m, label] : kInTree) {
        if (m == "base") continue;
        json s = json::object();
        for (const std::string& v : spec.settings) {
            const auto& [table, prefix] = spec.reference_rows.at(v);
            const auto t = paper.find(table);
            if (t == paper.end()) continue;
            const auto r = t->second.find(prefix + m);
            if (r == t->second.end()) continue;
            s[v] = Numbers(r->second.iou, r->second.miou, r->second.classes);
        }
        rows.push_back({{"name", label + " (paper)"},
                        {"group", "paper"},
                        {"kind", "paper (ProtoOcc, SemanticKITTI)"},
                        {"provenance",
                         "benchmark/reference/paper.yaml; not comparable with the "
                         "profile's numbers"},
                        {"settings", s}});
    }
}

// The mean mIoU over the settings a row has, and its t-interval over the seeds that every one of
// those settings ran (each seed's mean over the settings, then the mean over seeds).
void AddMeans(const LeaderboardSpec& spec, json& rows) {
    for (json& r : rows) {
        double sum = 0;
        int n = 0;
        std::map<std::uint64_t, std::pair<double, int>> by_seed;
        for (const std::string& v : spec.settings)
            if (r.at("settings").contains(v)) {
                const json& sv = r.at("settings").at(v);
                sum += sv.at("miou").get<double>();
                ++n;
                if (sv.contains("seeds"))
                    for (const json& x : sv.at("seeds")) {
                        auto& acc = by_seed[x.at("seed").get<std::uint64_t>()];
                        acc.first += x.at("miou").get<double>();
                        ++acc.second;
                    }
            }
        std::vector<double> per_seed;
        for (const auto& [seed, acc] : by_seed)
            if (acc.second == n) per_seed.push_back(acc.first / n);
        const Interval i = MeanInterval(per_seed);
        r["mean_miou"] = n > 0 ? sum / n : 0.0;
        r["mean_miou_half_width"] = i.has_interval ? json(i.half_width) : json(nullptr);
        r["seeds_n"] = static_cast<int>(per_seed.size());
        r["settings_done"] = n;
    }
}

// Ranks: by the mean; a row's rank is 1 + the number of rows (with as many settings) whose
// interval lies wholly above its own, so rows whose intervals overlap tie.
void AddRanks(json& rows) {
    const auto interval_of = [](const json& r) {
        Interval i;
        i.mean = r.at("mean_miou").get<double>();
        i.has_interval = !r.at("mean_miou_half_width").is_null();
        i.half_width = i.has_interval ? r.at("mean_miou_half_width").get<double>() : 0.0;
        return i;
    };
    for (json& r : rows) {
        if (r.at("group") == "paper") continue;
        const Interval mine = interval_of(r);
        int above = 0;
        for (const json& o : rows) {
            if (o.at("group") == "paper" || &o == &r) continue;
            if (o.at("settings_done") != r.at("settings_done")) {
                if (o.at("settings_done").get<int>() > r.at("settings_done").get<int>()) ++above;
                continue;
            }
            const Interval theirs = interval_of(o);
            if (theirs.mean > mine.mean && !theirs.Overlaps(mine)) ++above;
        }
        r["rank"] = above + 1;
    }
    for (json& r : rows) {
        if (!r.contains("rank")) continue;
        int same = 0;
        for (const json& o : rows)
            if (o.contains("rank") && o.at("rank") == r.at("rank")) ++same;
        r["tied"] = same > 1;
    }
}

std::string LeaderboardMarkdown(const json& rows, const LeaderboardSpec& spec,
                                const std::string& profile) {
    const auto F = [](const json& v) { return Fixed2(v.get<double>()); };
    std::ostringstream md;
    md << "# OccNL leaderboard: profile `" << profile << "`\n\n"
       << "mIoU (IoU) in percent on the refined valid labels, per training setting; mean = mean "
          "mIoU over the settings. Submissions and in-tree methods ran under the profile `"
       << profile
       << "`; the paper's rows (ProtoOcc on SemanticKITTI) are another setting, listed for "
          "reference only. With several seeds a cell is the mean over them ± the half-width of "
          "its 95 % Student t-interval; rows are ranked by the mean, and a row's rank is one "
          "more than the number of rows whose interval lies wholly above its own, so rows whose "
          "intervals overlap share a rank (marked =).\n\n| # | name | kind | mean mIoU |";
    for (const std::string& v : spec.settings) md << " " << v << " |";
    md << " provenance |\n|---:|---|---|---:|";
    for (std::size_t i = 0; i < spec.settings.size(); ++i) md << "---:|";
    md << "---|\n";
    std::vector<json> sorted(rows.begin(), rows.end());
    std::stable_sort(sorted.begin(), sorted.end(), [](const json& a, const json& b) {
        const bool pa = a.at("group") == "paper", pb = b.at("group") == "paper";
        if (pa != pb) return pb;  // the paper's rows after ours
        // Rows with every setting before those with some (a mean over fewer settings is not
        // comparable), then by the mean.
        const int na = a.at("settings_done"), nb = b.at("settings_done");
        if (na != nb) return na > nb;
        return a.at("mean_miou").get<double>() > b.at("mean_miou").get<double>();
    });
    const auto pm = [&](const json& v, const json& hw) {
        return hw.is_null() ? F(v) : F(v) + " ± " + F(hw);
    };
    for (const json& r : sorted) {
        const bool paper_row = r.at("group") == "paper";
        md << "| "
           << (paper_row ? std::string("-")
                         : (r.at("tied").get<bool>() ? "=" : "") +
                               std::to_string(r.at("rank").get<int>()))
           << " | " << MdCell(r.at("name").get<std::string>()) << " | "
           << MdCell(r.at("kind").get<std::string>()) << " | "
           << pm(r.at("mean_miou"), r.at("mean_miou_half_width"))
           << (r.at("seeds_n").get<int>() > 1 ? Str(" (", r.at("seeds_n").get<int>(), " seeds)")
                                              : "")
           << (r.at("settings_done").get<std::size_t>() < spec.settings.size()
                   ? Str(" (", r.at("settings_done").get<int>(), " of ", spec.settings.size(),
                         " settings)")
                   : "")
           << " |";
        for (const std::string& v : spec.settings) {
            if (r.at("settings").contains(v)) {
                const json& sv = r.at("settings").at(v);
                const json none;
                md << " " << pm(sv.at("miou"), sv.value("miou_half_width", none)) << " ("
                   << pm(sv.at("iou"), sv.value("iou_half_width", none)) << ") |";
            } else
                md << " - |";
        }
        md << " " << MdCell(r.at("provenance").get<std::string>()) << " |\n";
    }
    return md.str();
}

// A static page: the rows as JSON, the table built and sorted by the page's own script (no
// network, no external files).
std::string LeaderboardHtml(const json& rows, const LeaderboardSpec& spec,
                            const std::string& profile) {
    json data = {{"profile", profile}, {"settings", spec.settings}, {"rows", rows}};
    std::string payload = data.dump();
    // Script data ends at "</script" and changes state at "<!--": no "<" may reach it. In JSON a
    // "<" can only be inside a string, where \u003c means the same character.
    payload = ScriptSafeJson(payload);
    std::ostringstream html;
    html << R"(<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>OccNL leaderboard</title>
<style>
body{font-family:sans-serif;margin:2em}table{border-collapse:collapse}
th,td{border:1px solid #ccc;padding:3px 8px;text-align:right}th{cursor:pointer;background:#f4f4f4}
td.l,th.l{text-align:left}tr.paper{color:#777}tr.submission{background:#eef6ff}
</style></head><body>
<h1>OccNL leaderboard</h1>
<p id="about"></p>
<table id="board"><thead><tr id="head"></tr></thead><tbody id="rows"></tbody></table>
<p>Click a column to sort. mIoU (IoU) in percent; with several seeds, the mean &plusmn; the
half-width of its 95 % Student t-interval, and rows whose intervals overlap share a rank (=). The paper's rows come from another backbone and
data (ProtoOcc on SemanticKITTI) and are listed for reference only.</p>
<script id="data" type="application/json">)"
         << payload << R"(</script>
<script>
const data = JSON.parse(document.getElementById('data').textContent);
document.getElementById('about').textContent =
  'Profile ' + data.profile + ': submissions and in-tree methods trained and scored under it.';
const pm = (v, hw) => v.toFixed(2) + (hw === null || hw === undefined ? '' : ' \u00b1 ' + hw.toFixed(2));
const cols = [
  {key: 'rank', label: '#', num: r => r.rank === undefined ? 1e9 : -r.rank,
   text: r => r.rank === undefined ? '-' : (r.tied ? '=' : '') + r.rank},
  {key: 'name', label: 'name', text: r => r.name, cls: 'l'},
  {key: 'kind', label: 'kind', text: r => r.kind, cls: 'l'},
  {key: 'mean', label: 'mean mIoU', num: r => r.mean_miou,
   text: r => pm(r.mean_miou, r.mean_miou_half_width) +
     (r.seeds_n > 1 ? ' (' + r.seeds_n + ' seeds)' : '') +
     (r.settings_done < data.settings.length ?
     ' (' + r.settings_done + ' of ' + data.settings.length + ')' : '')}];
for (const s of data.settings)
  cols.push({key: s, label: s, num: r => r.settings[s] ? r.settings[s].miou : -1,
             text: r => r.settings[s] ? pm(r.settings[s].miou, r.settings[s].miou_half_width) +
               ' (' + pm(r.settings[s].iou, r.settings[s].iou_half_width) + ')' : '-'});
cols.push({key: 'provenance', label: 'provenance', text: r => r.provenance, cls: 'l'});
let sortKey = 'mean', descending = true;
function render() {
  const head = document.getElementById('head');
  head.innerHTML = '';
  for (const c of cols) {
    const th = document.createElement('th');
    th.textContent = c.label + (c.key === sortKey ? (descending ? ' \u25bc' : ' \u25b2') : '');
    if (c.cls) th.className = c.cls;
    th.onclick = () => { descending = c.key === sortKey ? !descending : true; sortKey = c.key; render(); };
    head.appendChild(th);
  }
  const col = cols.find(c => c.key === sortKey);
  const rows = data.rows.slice().sort((a, b) => {
    const pa = a.group === 'paper', pb = b.group === 'paper';
    if (pa !== pb) return pa ? 1 : -1;
    if (sortKey === 'mean' && a.settings_done !== b.settings_done)
      return b.settings_done - a.settings_done;
    const x = col.num ? col.num(a) : col.text(a), y = col.num ? col.num(b) : col.text(b);
    return (x < y ? -1 : x > y ? 1 : 0) * (descending ? -1 : 1);
  });
  const body = document.getElementById('rows');
  body.innerHTML = '';
  for (const r of rows) {
    const tr = document.createElement('tr');
    tr.className = r.group;
    tr.dataset.name = r.name;
    for (const c of cols) {
      const td = document.createElement('td');
      td.textContent = c.text(r);
      if (c.cls) td.className = c.cls;
      tr.appendChild(td);
    }
    body.appendChild(tr);
  }
}
render();
</script></body></html>
)";
    return html.str();
}

}  // namespace

void RenderLeaderboard(const fs::path& results) {
    const LeaderboardSpec spec = LoadLeaderboardSpec();
    const std::string profile = ResultsProfile(results);
    json rows = json::array();
    // Submissions, then the in-tree methods and the paper's rows.
    for (json& row : LoadEntryRows(results / "leaderboard" / "entries")) rows.push_back(row);
    AddInTreeRows(results, spec, profile, rows);
    AddPaperRows(spec, rows);
    AddMeans(spec, rows);
    AddRanks(rows);
    const fs::path dir = results / "leaderboard";
    io::MakeDirectories(dir);
    io::WriteAtomic(dir / "leaderboard.md", LeaderboardMarkdown(rows, spec, profile));
    io::WriteAtomic(dir / "leaderboard.html", LeaderboardHtml(rows, spec, profile));
}

}  // namespace occ::bench
