#pragma once

// The benchmark tests' data: the pack tests' synthetic tree (tests/pack/PackFixture.hpp) with a
// pack of every variant the tables and the leaderboard train on, built once per test program;
// and helpers to run occnl-bench.
#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "Spec.hpp"
#include "ToolRunner.hpp"
#include "occ/io/Files.hpp"
#include "occ/pack/Builder.hpp"
#include "pack/PackFixture.hpp"

namespace occ::test {

class BenchData {
  public:
    static const BenchData& Get() {
        static const std::unique_ptr<BenchData> data(new BenchData());
        return *data;
    }
    fs::path Kitti() const { return PackData::Get().Root(); }
    fs::path Pack() const { return dir_.path() / "pack"; }
    /// " --pack P --input K"
    std::string Data() const {
        return " --pack " + Pack().string() + " --input " + Kitti().string();
    }

  private:
    BenchData() {
        pack::BuildOptions o;
        o.variants = {"refined",    "asym-50",        "asym-70",     "asym-90",
                      "trail-mild", "trail-moderate", "trail-severe"};
        pack::BuildPack(PackData::Get().Root(), Pack(), PackData::Get().MakeRecipe(),
                        io::DefaultClassTable(), o);
    }
    TempDir dir_;
};

/// A benchmark data directory with one small table II of `rows` (and the real reference and
/// leaderboard), for OCCNL_BENCH_DIR.
inline fs::path BenchDirWith(const fs::path& dir, const std::string& rows) {
    const fs::path b = dir / "bench";
    fs::create_directories(b / "tables");
    fs::create_directories(b / "profiles");
    fs::create_directories(b / "reference");
    fs::create_directories(b / "leaderboard");
    const fs::path src = bench::BenchDir();
    fs::copy_file(src / "reference" / "paper.yaml", b / "reference" / "paper.yaml");
    fs::copy_file(src / "leaderboard" / "leaderboard.yaml", b / "leaderboard" / "leaderboard.yaml");
    WriteText(b / "tables" / "table2.yaml",
              "table: II\ntitle: a test table\nlayout: classes\ncolumns: [noise rate, method]\n"
              "rows:\n" +
                  rows);
    return b;
}

/// Waits (at most a minute) until some run of `results` has written `checkpoint`
/// ("epoch-2.pt"); returns whether one did.
inline bool WaitForCheckpoint(const fs::path& results, const std::string& checkpoint) {
    for (int i = 0; i < 3000; ++i) {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
        std::error_code ec;
        if (fs::exists(results / "runs", ec))
            for (const auto& e : fs::directory_iterator(results / "runs", ec))
                if (fs::exists(e.path() / "train" / "checkpoints" / checkpoint, ec)) return true;
    }
    return false;
}

inline RunResult RunBench(const std::string& args) { return RunProgram(OCCNL_BENCH_PATH, args); }

inline nlohmann::json ReadJson(const fs::path& p) { return nlohmann::json::parse(io::ReadText(p)); }

/// A copy of the smoke profile with `extra` YAML lines appended under `overrides` (written into
/// `dir`), e.g. "  train: {epochs: 4}".
inline fs::path SmokeProfile(const fs::path& dir, const std::string& name,
                             const std::string& train =
                                 "{epochs: 2, lr_steps: [2], "
                                 "validate_every: 0, batch_size: 2}") {
    const fs::path p = dir / (name + ".yaml");
    WriteText(p, "name: " + name +
                     "\n"
                     "description: a test profile\n"
                     "trainer_config: tiny-cpu.yaml\n"
                     "overrides:\n"
                     "  data: {train_sequences: [0], valid_sequences: [8], downsample: 2, "
                     "max_train_frames: 2}\n"
                     "  train: " +
                     train +
                     "\n"
                     "epoch_scale: 0.1\n"
                     "method_defaults:\n"
                     "  dpr-occ: {warmup_epochs: 12}\n"
                     "data_note: a test\n");
    return p;
}

}  // namespace occ::test
