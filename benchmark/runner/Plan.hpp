#pragma once

// From table rows to training runs: each row resolves to one complete training configuration
// (the profile's, with the row's variant and method), and its run id is a hash of that
// configuration, the pack id, the device and the tool version. Rows that resolve to the same
// configuration (the paper's "Ours at 70 %" is in five tables) share one run.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "Config.hpp"
#include "Spec.hpp"

namespace occ::bench {

/// How a key given in the paper's epochs becomes a profile's (epoch_scale s).
enum class EpochRule {
    kCount,     ///< a number of epochs (E_w): lround(v s), 0 stays 0, else at least 1
    kPerEpoch,  ///< an amount per epoch (gamma, K's step): v / s
    kHorizon,   ///< a length in epochs, fractional (an EMA horizon): v s
    kFromEpoch  ///< a 1-based epoch a change starts at (an lr step): lround((v - 1) s) + 1
};

/// The method keys given in epochs, with their rules (the profile's epoch_scale applies).
const std::vector<std::pair<std::string, EpochRule>>& EpochValuedKeys();

/// `value` (a key's text, paper units) under `scale`; throws naming `where` for a value that is
/// not a finite number in [0, 1e6].
double ScaleEpochValue(const std::string& value, EpochRule rule, double scale,
                       const std::string& where);

/// The complete training configuration text for `variant` and `method` with `overrides` (the
/// paper's units) under `profile`: the profile's trainer configuration, the variant as training
/// targets, the method section = the profile's method defaults, then the overrides, epoch-valued
/// keys scaled. Checked and resolved by the trainer's own parser (every default written out).
/// `seed`, when given, is the training seed (train.seed). `resolve_method` false leaves the
/// method section unresolved (a plugin's method, which the trainer resolves after loading the
/// plugin).
std::string ResolveConfig(const Profile& profile, const std::string& variant,
                          const std::string& method, const train::MethodParams& overrides,
                          const std::string& what, std::optional<std::uint64_t> seed = {},
                          bool resolve_method = true);

/// The seeds a row runs with: its own, else the profile's, else the profile configuration's
/// train.seed (one run).
std::vector<std::uint64_t> SeedsOf(const Profile& profile, const std::vector<std::uint64_t>& row);

/// 16 hex digits of SHA-256 over the configuration text, the pack id, the device and the tool
/// version (occ::Version(), not the commit: a rebuild does not invalidate results).
std::string RunId(const std::string& config_yaml, const std::string& pack_id,
                  const std::string& device, const std::string& extra = "");

/// One seed of one table row: a run.
struct PlannedRow {
    std::string table;    ///< I .. VII
    std::string row;      ///< the row id
    std::string key;      ///< "II/asym-50/agce"
    std::string variant;  ///< training variant
    std::string method;
    std::uint64_t seed = 1;                ///< the training seed (train.seed)
    int row_seeds = 1;                     ///< how many seeds the row has
    std::vector<std::uint64_t> all_seeds;  ///< every seed of the row (this one among them)
    std::string config_yaml;
    std::string run_id;
    /// The key of this seed in RESULTS/rows.json: "II/asym-50/agce/seed-2".
    std::string IndexKey() const;
    /// How progress and errors name it: the key, with "/seed-N" when the row has several seeds.
    std::string Label() const;
};

/// The seed of an index key ("II/asym-50/agce/seed-2" -> 2); nullopt for a key without one (a
/// results directory written before seeds).
std::optional<std::uint64_t> SeedOfIndexKey(const std::string& index_key, const std::string& key);

/// Every row of `tables` under `profile` for the pack `pack_id`, one PlannedRow per seed.
std::vector<PlannedRow> PlanRows(const Profile& profile, const std::vector<TableSpec>& tables,
                                 const std::string& pack_id);

/// The distinct run ids of `rows`, in first-appearance order.
std::vector<std::string> DistinctRuns(const std::vector<PlannedRow>& rows);

/// The pack id of the pack at `dir` (its manifest), checked to be an OccNL pack.
std::string PackId(const fs::path& dir);

}  // namespace occ::bench
