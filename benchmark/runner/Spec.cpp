#include "Spec.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cstdlib>
#include <set>
#include <sstream>

#include "Plan.hpp"
#include "YamlUtil.hpp"
#include "methods/MethodYaml.hpp"
#include "occ/core/DataPath.hpp"
#include "occ/core/Error.hpp"
#include "occ/io/Files.hpp"

namespace occ::bench {

namespace {

fs::path FirstExisting(const char* env, const std::vector<fs::path>& candidates,
                       const std::string& probe, const std::string& what) {
    if (const char* e = std::getenv(env); e != nullptr && *e != '\0') {
        if (!fs::exists(fs::path(e) / probe))
            Fail(env, "=", e, ": has no ", probe, " (the ", what, ")");
        return e;
    }
    std::string tried;
    for (const fs::path& c : candidates) {
        if (fs::exists(c / probe)) return c;
        tried += (tried.empty() ? "" : ", ") + c.string();
    }
    Fail("cannot find the ", what, " (", probe, "); tried ", tried, "; set ", env);
}

}  // namespace

train::MethodParams ReadMethodParams(const YAML::Node& node, const std::string& where) {
    if (!node) {
        train::MethodParams p;
        p.where = where;
        return p;
    }
    const train::MethodConfig m = train::ReadMethodSection(node, where);
    if (!m.name.empty()) Fail(where, ": 'name' is not a method key here");
    return m.params;
}

std::vector<std::uint64_t> ReadSeeds(const YAML::Node& node, const std::string& where) {
    std::vector<std::uint64_t> seeds;
    if (!node) return seeds;
    if (!node.IsSequence() || node.size() == 0)
        Fail(where, ": seeds must be a non-empty list of integers, e.g. [1, 2, 3]");
    std::set<std::uint64_t> seen;
    for (std::size_t i = 0; i < node.size(); ++i) {
        const std::string text = node[i].IsScalar() ? node[i].Scalar() : "";
        std::size_t used = 0;
        unsigned long long v = 0;
        try {
            if (text.empty() || text[0] == '-') throw std::invalid_argument(text);
            v = std::stoull(text, &used);
        } catch (const std::exception&) {
            used = 0;
        }
        if (used == 0 || used != text.size())
            Fail(where, ": seeds[", i, "]: '", text, "' is not a non-negative integer");
        if (!seen.insert(v).second) Fail(where, ": seeds[", i, "]: seed ", v, " repeats");
        seeds.push_back(v);
    }
    return seeds;
}

namespace {

const std::vector<std::string>& TableOrder() {
    static const std::vector<std::string> order = {"I", "II", "III", "IV", "V", "VI", "VII"};
    return order;
}

}  // namespace

fs::path BenchDir() {
    return FirstExisting(
        "OCCNL_BENCH_DIR",
        InstalledFirst("benchmark", {OCCNL_BENCH_SOURCE_DIR, OCCNL_BENCH_INSTALL_DIR}), "tables",
        "benchmark data directory");
}

fs::path TrainerConfigDir() {
    return FirstExisting("OCCNL_TRAINER_CONFIGS",
                         InstalledFirst("trainer-configs", {OCCNL_TRAINER_CONFIG_SOURCE_DIR,
                                                            OCCNL_TRAINER_CONFIG_INSTALL_DIR}),
                         "tiny-cpu.yaml", "trainer configurations");
}

const RowSpec* TableSpec::Find(const std::string& id) const {
    for (const RowSpec& r : rows)
        if (r.id == id) return &r;
    return nullptr;
}

const ReferenceRow* Reference::Find(const std::string& table, const std::string& row) const {
    const auto t = tables.find(table);
    if (t == tables.end()) return nullptr;
    const auto r = t->second.find(row);
    return r == t->second.end() ? nullptr : &r->second;
}

TableSpec LoadTable(const fs::path& path) {
    const std::string what = path.string();
    const YAML::Node root = yaml::LoadFile(path);
    yaml::OnlyKeys(root, {"table", "title", "layout", "columns", "rows"}, what);
    TableSpec t;
    t.source = path;
    t.table = yaml::Required<std::string>(root, "table", what);
    if (std::find(TableOrder().begin(), TableOrder().end(), t.table) == TableOrder().end())
        Fail(what, ": table: '", t.table, "' is not one of I .. VII");
    t.title = yaml::Required<std::string>(root, "title", what);
    t.layout = yaml::Required<std::string>(root, "layout", what);
    if (t.layout != "classes" && t.layout != "summary")
        Fail(what, ": layout: '", t.layout, "' is not one of classes, summary");
    t.columns = yaml::Required<std::vector<std::string>>(root, "columns", what);
    const YAML::Node rows = root["rows"];
    if (!rows || !rows.IsSequence() || rows.size() == 0)
        Fail(what, ": rows must be a non-empty list");
    std::set<std::string> ids;
    for (std::size_t i = 0; i < rows.size(); ++i) {
        const YAML::Node r = rows[i];
        const std::string where = Str(what, ": rows[", i, "]");
        yaml::OnlyKeys(r, {"id", "cells", "variant", "method", "overrides", "seeds"}, where);
        RowSpec row;
        row.id = yaml::Required<std::string>(r, "id", where);
        if (!ids.insert(row.id).second) Fail(where, ": id '", row.id, "' repeats");
        row.cells = yaml::Required<std::vector<std::string>>(r, "cells", where);
        if (row.cells.size() != t.columns.size())
            Fail(where, ": ", row.cells.size(), " cells for ", t.columns.size(), " columns");
        row.variant = yaml::Required<std::string>(r, "variant", where);
        row.method = yaml::Required<std::string>(r, "method", where);
        row.overrides = ReadMethodParams(r["overrides"], where + ".overrides");
        row.seeds = ReadSeeds(r["seeds"], where);
        t.rows.push_back(std::move(row));
    }
    return t;
}

std::vector<TableSpec> LoadTables() {
    std::vector<TableSpec> tables;
    const fs::path dir = BenchDir() / "tables";
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(dir))
        if (e.path().extension() == ".yaml") files.push_back(e.path());
    for (const fs::path& f : files) tables.push_back(LoadTable(f));
    const auto rank = [](const TableSpec& t) {
        return std::find(TableOrder().begin(), TableOrder().end(), t.table) - TableOrder().begin();
    };
    std::sort(tables.begin(), tables.end(),
              [&](const TableSpec& a, const TableSpec& b) { return rank(a) < rank(b); });
    for (std::size_t i = 1; i < tables.size(); ++i)
        if (tables[i].table == tables[i - 1].table)
            Fail(tables[i].source.string(), ": table ", tables[i].table, " is also defined in ",
                 tables[i - 1].source.string());
    return tables;
}

std::vector<TableSpec> SelectTables(const std::vector<std::string>& names) {
    std::vector<TableSpec> all = LoadTables();
    if (names.empty() || (names.size() == 1 && names[0] == "all")) return all;
    std::set<std::string> wanted;
    for (const std::string& n : names) {
        std::string k = n;
        if (k.rfind("table", 0) == 0 && k.size() > 5) {
            const int i = std::atoi(k.c_str() + 5);  // "table2" -> "II"
            if (i >= 1 && i <= static_cast<int>(TableOrder().size()))
                k = TableOrder()[static_cast<std::size_t>(i - 1)];
        }
        const bool known =
            std::any_of(all.begin(), all.end(), [&](const TableSpec& t) { return t.table == k; });
        if (!known) Fail("no table '", n, "' (tables: I .. VII, table1 .. table7, or all)");
        wanted.insert(k);
    }
    std::vector<TableSpec> out;
    for (TableSpec& t : all)
        if (wanted.count(t.table) != 0) out.push_back(std::move(t));
    return out;
}

std::string Profile::RunDevice() const {
    return processes > 1 ? Str(device, " x ", processes, " processes") : device;
}

namespace {

std::string Number(double v) {
    std::ostringstream o;
    o << v;
    return o.str();
}

// The profile's `schedule:` (the paper's epochs, lr steps and EMA horizon), scaled by
// epoch_scale into the configuration's train section; each change noted in `p.scaled`.
void ApplySchedule(const YAML::Node& sched, const std::string& what, Profile& p, YAML::Node& base) {
    const std::string where = what + ": schedule";
    if (!sched.IsMap()) Fail(where, " must be a mapping");
    yaml::OnlyKeys(sched, {"epochs", "lr_steps", "ema_horizon_epochs"}, where);
    YAML::Node train = base["train"];
    const auto scalar = [&](const char* key, EpochRule rule) {
        const YAML::Node n = sched[key];
        if (!n) return;
        if (!n.IsScalar()) Fail(where, ".", key, ": expected a number");
        const double v = ScaleEpochValue(n.Scalar(), rule, p.epoch_scale, where + "." + key);
        if (rule == EpochRule::kCount && v < 1) Fail(where, ".", key, ": must be >= 1");
        train[key] =
            rule == EpochRule::kCount ? YAML::Node(static_cast<long long>(v)) : YAML::Node(v);
        p.scaled.push_back(Str("train.", key, " ", n.Scalar(), " -> ", Number(v)));
    };
    scalar("epochs", EpochRule::kCount);
    scalar("ema_horizon_epochs", EpochRule::kHorizon);
    if (const YAML::Node steps = sched["lr_steps"]) {
        if (!steps.IsSequence()) Fail(where, ".lr_steps: expected a list of epochs");
        YAML::Node out(YAML::NodeType::Sequence);
        std::string from, to;
        for (std::size_t i = 0; i < steps.size(); ++i) {
            const std::string text = steps[i].IsScalar() ? steps[i].Scalar() : "";
            const double v = ScaleEpochValue(text, EpochRule::kFromEpoch, p.epoch_scale,
                                             where + ".lr_steps[" + std::to_string(i) + "]");
            out.push_back(static_cast<long long>(v));
            from += (i ? ", " : "") + text;
            to += (i ? ", " : "") + Number(v);
        }
        out.SetStyle(YAML::EmitterStyle::Flow);
        train["lr_steps"] = out;
        p.scaled.push_back(Str("train.lr_steps [", from, "] -> [", to, "]"));
    }
}

// Notes the epoch-valued keys of one method's defaults as the rows will see them.
void NoteScaledMethodKeys(const std::string& method, const train::MethodParams& params,
                          Profile& p) {
    for (const auto& [key, rule] : EpochValuedKeys()) {
        const auto it = params.Scalars().find(key);
        if (it == params.Scalars().end()) continue;
        const double v = ScaleEpochValue(it->second, rule, p.epoch_scale, params.where + "." + key);
        p.scaled.push_back(Str(method, ".", key, " ", it->second, " -> ", Number(v)));
    }
}

}  // namespace

std::string ScaledSummary(const Profile& p) {
    std::string s = Str("epoch_scale ", Number(p.epoch_scale));
    if (p.scaled.empty()) return s + ": nothing scaled";
    for (std::size_t i = 0; i < p.scaled.size(); ++i) s += (i ? ", " : ": ") + p.scaled[i];
    return s;
}

Profile LoadProfile(const std::string& name_or_path) {
    const bool is_path = name_or_path.find('/') != std::string::npos ||
                         fs::path(name_or_path).extension() == ".yaml";
    const fs::path path =
        is_path ? fs::path(name_or_path) : BenchDir() / "profiles" / (name_or_path + ".yaml");
    if (!is_path && !fs::exists(path)) {
        std::vector<std::string> found;
        for (const auto& e : fs::directory_iterator(BenchDir() / "profiles"))
            if (e.path().extension() == ".yaml") found.push_back(e.path().stem().string());
        std::sort(found.begin(), found.end());
        std::string names;
        for (const std::string& n : found) names += (names.empty() ? "" : ", ") + n;
        Fail("no profile '", name_or_path, "' (profiles: ", names, ")");
    }
    const std::string what = path.string();
    const YAML::Node root = yaml::LoadFile(path);
    yaml::OnlyKeys(root,
                   {"name", "description", "trainer_config", "overrides", "schedule", "epoch_scale",
                    "method_defaults", "device", "predict_ema", "data_note", "seeds", "scheduler"},
                   what);
    Profile p;
    p.source = path;
    p.name = yaml::Required<std::string>(root, "name", what);
    p.description = yaml::Optional<std::string>(root, "description", what, "");
    p.data_note = yaml::Optional<std::string>(root, "data_note", what, "");
    const std::string config = yaml::Required<std::string>(root, "trainer_config", what);
    p.trainer_config = config.find('/') != std::string::npos ? path.parent_path() / config
                                                             : TrainerConfigDir() / config;
    p.epoch_scale = yaml::Optional<double>(root, "epoch_scale", what, 1.0);
    if (!(p.epoch_scale > 0)) Fail(what, ": epoch_scale must be positive");
    p.device = yaml::Optional<std::string>(root, "device", what, "cpu");
    p.predict_ema = yaml::Optional<bool>(root, "predict_ema", what, false);
    p.seeds = ReadSeeds(root["seeds"], what);
    if (const YAML::Node s = root["scheduler"]) {
        const std::string where = what + ": scheduler";
        yaml::OnlyKeys(s, {"cpus", "memory", "time", "gpus", "partition", "processes"}, where);
        p.processes = yaml::Optional<int>(s, "processes", where, 1);
        if (p.processes < 1) Fail(where, ": processes must be >= 1");
        p.task.cpus = yaml::Optional<int>(s, "cpus", where, 1);
        p.task.memory = yaml::Optional<std::string>(s, "memory", where, "");
        p.task.time = yaml::Optional<std::string>(s, "time", where, "");
        p.task.gpus = yaml::Optional<int>(s, "gpus", where, 0);
        p.task.partition = yaml::Optional<std::string>(s, "partition", where, "");
        if (p.task.cpus < 1 || p.task.gpus < 0) Fail(where, ": cpus >= 1 and gpus >= 0");
    }
    YAML::Node base = yaml::LoadFile(p.trainer_config);
    if (const YAML::Node o = root["overrides"]) {
        if (!o.IsMap()) Fail(what, ": overrides must be a mapping");
        if (o["method"]) Fail(what, ": overrides.method: rows choose the method (method_defaults)");
        yaml::Merge(base, o);
    }
    // The runner scores every valid frame; a subset would be a different benchmark.
    if (base["data"] && base["data"]["max_valid_frames"] &&
        base["data"]["max_valid_frames"].as<int>() != 0)
        Fail(what, ": data.max_valid_frames must be 0: every valid frame is scored");
    if (const YAML::Node sched = root["schedule"]) ApplySchedule(sched, what, p, base);
    p.base_yaml = yaml::Dump(base);
    if (const YAML::Node d = root["method_defaults"]) {
        if (!d.IsMap()) Fail(what, ": method_defaults must be a mapping of method -> keys");
        for (const auto& e : d) {
            const std::string m = e.first.as<std::string>();
            p.method_defaults[m] = ReadMethodParams(e.second, what + ": method_defaults." + m);
            NoteScaledMethodKeys(m, p.method_defaults[m], p);
        }
    }
    return p;
}

Reference LoadReference(const fs::path& path) {
    const std::string what = path.string();
    const YAML::Node root = yaml::LoadFile(path);
    yaml::OnlyKeys(root, {"source", "backbone", "data", "classes", "tables"}, what);
    Reference ref;
    ref.classes = yaml::Required<std::vector<std::string>>(root, "classes", what);
    if (ref.classes.size() != 19) Fail(what, ": classes must name the 19 classes");
    ref.backbone = yaml::Optional<std::string>(root, "backbone", what, "");
    ref.data = yaml::Optional<std::string>(root, "data", what, "");
    const YAML::Node tables = root["tables"];
    if (!tables || !tables.IsMap()) Fail(what, ": tables must be a mapping");
    for (const auto& t : tables) {
        const std::string name = t.first.as<std::string>();
        for (const auto& r : t.second) {
            const std::string id = r.first.as<std::string>();
            const std::string where = what + ": tables." + name + "." + id;
            yaml::OnlyKeys(r.second, {"iou", "miou", "classes"}, where);
            ReferenceRow row;
            row.iou = yaml::Required<double>(r.second, "iou", where);
            row.miou = yaml::Required<double>(r.second, "miou", where);
            row.classes = yaml::Optional<std::vector<double>>(r.second, "classes", where, {});
            if (!row.classes.empty() && row.classes.size() != 19)
                Fail(where, ": classes has ", row.classes.size(), " values, expected 19");
            ref.tables[name][id] = std::move(row);
        }
    }
    return ref;
}

Reference LoadPaperReference() { return LoadReference(BenchDir() / "reference" / "paper.yaml"); }

LeaderboardSpec LoadLeaderboardSpec() {
    const fs::path path = BenchDir() / "leaderboard" / "leaderboard.yaml";
    const std::string what = path.string();
    const YAML::Node root = yaml::LoadFile(path);
    yaml::OnlyKeys(root, {"settings"}, what);
    LeaderboardSpec s;
    const YAML::Node settings = root["settings"];
    if (!settings || !settings.IsSequence() || settings.size() == 0)
        Fail(what, ": settings must be a non-empty list");
    for (std::size_t i = 0; i < settings.size(); ++i) {
        const std::string where = Str(what, ": settings[", i, "]");
        yaml::OnlyKeys(settings[i], {"variant", "reference_table"}, where);
        const std::string v = yaml::Required<std::string>(settings[i], "variant", where);
        s.settings.push_back(v);
        s.reference_rows[v] = {yaml::Required<std::string>(settings[i], "reference_table", where),
                               v + "/"};
    }
    return s;
}

}  // namespace occ::bench
