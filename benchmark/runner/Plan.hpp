#pragma once

// From table rows to training runs: each row resolves to one complete training configuration
// (the profile's, with the row's variant and method), and its run id is a hash of that
// configuration, the pack id, the device and the tool version. Rows that resolve to the same
// configuration (the paper's "Ours at 70 %" is in five tables) share one run.
#include <string>
#include <vector>

#include "Config.hpp"
#include "Spec.hpp"

namespace occ::bench {

/// Method keys whose values are epochs (scaled by the profile's epoch_scale).
const std::vector<std::string>& EpochValuedKeys();

/// The complete training configuration text for `variant` and `method` with `overrides` (the
/// paper's units) under `profile`: the profile's trainer configuration, the variant as training
/// targets, the method section = the profile's method defaults, then the overrides, epoch-valued
/// keys scaled. Checked and resolved by the trainer's own parser (every default written out).
/// `resolve_method` false leaves the method section unresolved (a plugin's method, which the
/// trainer resolves after loading the plugin).
std::string ResolveConfig(const Profile& profile, const std::string& variant,
                          const std::string& method, const train::MethodParams& overrides,
                          const std::string& what, bool resolve_method = true);

/// 16 hex digits of SHA-256 over the configuration text, the pack id, the device and the tool
/// version (occ::Version(), not the commit: a rebuild does not invalidate results).
std::string RunId(const std::string& config_yaml, const std::string& pack_id,
                  const std::string& device, const std::string& extra = "");

struct PlannedRow {
    std::string table;    ///< I .. VII
    std::string row;      ///< the row id
    std::string key;      ///< "II/asym-50/agce"
    std::string variant;  ///< training variant
    std::string method;
    std::string config_yaml;
    std::string run_id;
};

/// Every row of `tables` under `profile` for the pack `pack_id`.
std::vector<PlannedRow> PlanRows(const Profile& profile, const std::vector<TableSpec>& tables,
                                 const std::string& pack_id);

/// The distinct run ids of `rows`, in first-appearance order.
std::vector<std::string> DistinctRuns(const std::vector<PlannedRow>& rows);

/// The pack id of the pack at `dir` (its manifest), checked to be an OccNL pack.
std::string PackId(const fs::path& dir);

}  // namespace occ::bench
