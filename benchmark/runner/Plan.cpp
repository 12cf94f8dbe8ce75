#include "Plan.hpp"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <set>

#include "Util.hpp"
#include "YamlUtil.hpp"
#include "occ/core/Version.hpp"
#include "occ/io/Files.hpp"
#include "occ/pack/Pack.hpp"

namespace occ::bench {

const std::vector<std::pair<std::string, EpochRule>>& EpochValuedKeys() {
    static const std::vector<std::pair<std::string, EpochRule>> keys = {
        {"warmup_epochs", EpochRule::kCount},
        {"gamma", EpochRule::kPerEpoch},
        {"proto_horizon_epochs", EpochRule::kHorizon},
    };
    return keys;
}

double ScaleEpochValue(const std::string& value, EpochRule rule, double scale,
                       const std::string& where) {
    double v = 0;
    std::size_t used = 0;
    try {
        v = std::stod(value, &used);
    } catch (const std::exception&) {
        used = 0;
    }
    // Checked before scaling: a negative or huge value must not be rounded into range (#33).
    if (used == 0 || used != value.size() || !std::isfinite(v) || v < 0 || v > 1e6)
        Fail(where, ": '", value, "' is not a number of epochs in [0, 1e6]");
    switch (rule) {
        case EpochRule::kCount:
            return v == 0 ? 0.0 : static_cast<double>(std::max<long>(1, std::lround(v * scale)));
        case EpochRule::kPerEpoch:
            return v / scale;
        case EpochRule::kHorizon:
            return v * scale;
        case EpochRule::kFromEpoch:
            if (v < 1) Fail(where, ": '", value, "' is not an epoch (>= 1)");
            return static_cast<double>(std::lround((v - 1) * scale) + 1);
    }
    return v;
}

namespace {

std::optional<EpochRule> RuleOf(const std::string& key) {
    for (const auto& [k, rule] : EpochValuedKeys())
        if (k == key) return rule;
    return std::nullopt;
}

// The shortest text of a scaled value (integers without a fraction).
YAML::Node ScaledNode(double v) {
    if (v == std::floor(v) && std::fabs(v) < 1e15) return YAML::Node(static_cast<long long>(v));
    return YAML::Node(v);
}

// Writes `params` into the YAML mapping `node`, epoch-valued keys scaled.
void Apply(YAML::Node& node, const train::MethodParams& params, double scale) {
    for (const auto& [key, value] : params.Scalars()) {
        const std::optional<EpochRule> rule = RuleOf(key);
        if (rule)
            node[key] = ScaledNode(ScaleEpochValue(value, *rule, scale, params.where + "." + key));
        else
            node[key] = YAML::Load(value);
    }
    for (const auto& [key, items] : params.Lists()) {
        YAML::Node list(YAML::NodeType::Sequence);
        for (const std::string& i : items) list.push_back(YAML::Load(i));
        node[key] = list;
    }
}

}  // namespace

std::string ResolveConfig(const Profile& profile, const std::string& variant,
                          const std::string& method, const train::MethodParams& overrides,
                          const std::string& what, std::optional<std::uint64_t> seed,
                          bool resolve_method) {
    YAML::Node root = yaml::LoadText(profile.base_yaml, profile.trainer_config.string());
    root["name"] = "occnl-bench";
    if (seed) root["train"]["seed"] = *seed;
    root["data"]["train_variant"] = variant;
    YAML::Node m(YAML::NodeType::Map);
    m["name"] = method;
    const auto d = profile.method_defaults.find(method);
    if (d != profile.method_defaults.end()) Apply(m, d->second, profile.epoch_scale);
    Apply(m, overrides, profile.epoch_scale);
    if (!resolve_method) {
        // Checked by the trainer's parser with the method left out, then written back as given.
        root.remove("method");
        std::string text = train::ParseTrainConfig(yaml::Dump(root), what).ToYaml();
        YAML::Node checked = yaml::LoadText(text, what);
        checked["method"] = m;
        return yaml::Dump(checked);
    }
    root["method"] = m;
    return train::ParseTrainConfig(yaml::Dump(root), what).ToYaml();
}

std::string RunId(const std::string& config_yaml, const std::string& pack_id,
                  const std::string& device, const std::string& extra) {
    return HashText(config_yaml + "\n# pack " + pack_id + "\n# device " + device + "\n# occnl " +
                    Version() + "\n" + extra)
        .substr(0, 16);
}

std::vector<std::uint64_t> SeedsOf(const Profile& profile, const std::vector<std::uint64_t>& row) {
    if (!row.empty()) return row;
    if (!profile.seeds.empty()) return profile.seeds;
    return {train::ParseTrainConfig(profile.base_yaml, profile.trainer_config.string()).seed};
}

std::string PlannedRow::IndexKey() const { return key + "/seed-" + std::to_string(seed); }

std::string PlannedRow::Label() const { return row_seeds > 1 ? IndexKey() : key; }

std::optional<std::uint64_t> SeedOfIndexKey(const std::string& index_key, const std::string& key) {
    const std::string prefix = key + "/seed-";
    if (index_key.rfind(prefix, 0) != 0) return std::nullopt;
    const std::string digits = index_key.substr(prefix.size());
    if (digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos)
        return std::nullopt;
    return std::stoull(digits);
}

std::vector<PlannedRow> PlanRows(const Profile& profile, const std::vector<TableSpec>& tables,
                                 const std::string& pack_id) {
    std::vector<PlannedRow> out;
    for (const TableSpec& t : tables) {
        for (const RowSpec& r : t.rows) {
            const std::vector<std::uint64_t> seeds = SeedsOf(profile, r.seeds);
            for (const std::uint64_t seed : seeds) {
                PlannedRow p;
                p.table = t.table;
                p.row = r.id;
                p.key = t.table + "/" + r.id;
                p.variant = r.variant;
                p.method = r.method;
                p.seed = seed;
                p.row_seeds = static_cast<int>(seeds.size());
                p.all_seeds = seeds;
                p.config_yaml = ResolveConfig(profile, r.variant, r.method, r.overrides,
                                              t.source.string() + ": row " + r.id, seed);
                p.run_id = RunId(p.config_yaml, pack_id, profile.RunDevice());
                out.push_back(std::move(p));
            }
        }
    }
    return out;
}

std::vector<std::string> DistinctRuns(const std::vector<PlannedRow>& rows) {
    std::vector<std::string> ids;
    std::set<std::string> seen;
    for (const PlannedRow& r : rows)
        if (seen.insert(r.run_id).second) ids.push_back(r.run_id);
    return ids;
}

std::string PackId(const fs::path& dir) {
    if (!pack::IsPack(dir)) Fail(dir.string(), ": not an OccNL pack (no pack manifest.json)");
    const nlohmann::json m = nlohmann::json::parse(io::ReadText(dir / "manifest.json"));
    return m.at("pack_id").get<std::string>();
}

}  // namespace occ::bench
