#pragma once

// What the benchmark runs, as data (docs/benchmark.md): the paper's tables (benchmark/tables/),
// the profiles that size them (benchmark/profiles/), the paper's reference numbers
// (benchmark/reference/paper.yaml) and the leaderboard's settings. All YAML, read at run time and
// checked strictly: an unknown key or a bad value is an error naming the file and the key.
#include <array>
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "methods/MethodConfig.hpp"
#include "occ/io/JobScript.hpp"

namespace YAML {
class Node;
}

namespace occ::bench {

namespace fs = std::filesystem;

/// The benchmark's data directory (tables/, profiles/, reference/, leaderboard/): $OCCNL_BENCH_DIR,
/// the source tree's benchmark/, or the installed share/occnl/benchmark.
fs::path BenchDir();
/// The trainer's configurations directory (trainer/configs/ or share/occnl/trainer-configs).
fs::path TrainerConfigDir();

/// One row of a table: which training variant, which method with which overrides.
struct RowSpec {
    std::string id;                    ///< unique in its table; the key in paper.yaml
    std::vector<std::string> cells;    ///< the row's label cells, one per table column
    std::string variant;               ///< the pack variant of the training targets
    std::string method;                ///< a registered method name
    train::MethodParams overrides;     ///< method keys (the paper's epochs for epoch-valued keys)
    std::vector<std::uint64_t> seeds;  ///< training seeds; empty: the profile's
};

struct TableSpec {
    std::string table;  ///< the paper's numbering: I .. VII
    std::string title;
    std::string layout;                ///< classes (IoU, mIoU, 19 classes) | summary (IoU, mIoU)
    std::vector<std::string> columns;  ///< the label columns
    std::vector<RowSpec> rows;
    fs::path source;
    const RowSpec* Find(const std::string& id) const;
};

/// A profile: the training configuration every row starts from, and how the paper's settings map
/// onto it.
struct Profile {
    std::string name;
    std::string description;
    fs::path trainer_config;  ///< the trainer configuration the rows start from
    std::string base_yaml;    ///< its text with the profile's overrides merged in
    /// The paper's epochs -> this profile's: `schedule:` (epochs, lr steps, EMA horizon) and the
    /// epoch-valued method keys (warmup_epochs, gamma, proto_horizon_epochs) are scaled by it
    /// (Plan.hpp's EpochRule says how each).
    double epoch_scale = 1.0;
    std::map<std::string, train::MethodParams> method_defaults;  ///< per method, paper units
    /// What epoch_scale changed, one "key before -> after" each (`schedule:` and the method
    /// defaults' epoch-valued keys), printed by occnl-bench list and run.
    std::vector<std::string> scaled;
    std::string device = "cpu";
    bool predict_ema = false;  ///< score the EMA teacher instead of the trained model
    std::string data_note;     ///< what the data is (printed in every report)
    /// The training seeds every row runs with (each seed its own run); empty: the trainer
    /// configuration's own train.seed, once.
    std::vector<std::uint64_t> seeds;
    /// What one run asks of a cluster scheduler (`scheduler:` in the profile; occnl-bench plan).
    io::TaskResources task;
    /// Processes per run (`scheduler: {processes: N}`): occnl-train as N data-parallel ranks on
    /// the runner's machine, one per GPU with device cuda (docs/scale-out.md). Part of the run id.
    int processes = 1;
    /// What the run id hashes as the device: "cuda", or "cuda x 4 processes".
    std::string RunDevice() const;
    fs::path source;
};

/// "epoch_scale S: key a -> b, ..." for the user (what the profile scaled).
std::string ScaledSummary(const Profile& p);

/// The paper's numbers of one row (percent). `classes` in the paper's column order (ClassOrder).
struct ReferenceRow {
    double iou = 0.0, miou = 0.0;
    std::vector<double> classes;  ///< empty where the paper prints only IoU / mIoU
};

struct Reference {
    std::vector<std::string> classes;  ///< class names, the paper's column order
    std::string backbone, data;
    std::map<std::string, std::map<std::string, ReferenceRow>> tables;  ///< table -> row id
    const ReferenceRow* Find(const std::string& table, const std::string& row) const;
};

/// Settings of the leaderboard (benchmark/leaderboard/leaderboard.yaml).
struct LeaderboardSpec {
    std::vector<std::string> settings;  ///< training variants, e.g. asym-50 ... trail-severe
    /// For each setting, the reference rows: table and the row-id prefix (e.g. II, asym-50/).
    std::map<std::string, std::pair<std::string, std::string>> reference_rows;
};

/// A `seeds` list (distinct non-negative integers, at least one) from `node`; empty if absent.
std::vector<std::uint64_t> ReadSeeds(const YAML::Node& node, const std::string& where);

/// Method keys from a YAML mapping (scalars or lists of scalars); `where` names it in messages.
train::MethodParams ReadMethodParams(const YAML::Node& node, const std::string& where);

TableSpec LoadTable(const fs::path& path);
/// Every table of BenchDir()/tables, in the paper's order.
std::vector<TableSpec> LoadTables();
/// A profile by name (BenchDir()/profiles/NAME.yaml) or by path (anything with a '/' or .yaml).
Profile LoadProfile(const std::string& name_or_path);
Reference LoadReference(const fs::path& path);
Reference LoadPaperReference();
LeaderboardSpec LoadLeaderboardSpec();

/// The tables named on a command line (I .. VII, "table2", or "all"), in the paper's order.
std::vector<TableSpec> SelectTables(const std::vector<std::string>& names);

}  // namespace occ::bench
