// occnl pack build | verify | info | diff | export: versioned, verifiable OccNL label packs.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <tuple>
#include <vector>

#include "ClassesOption.hpp"
#include "Commands.hpp"
#include "OutputOption.hpp"
#include "Progress.hpp"
#include "occ/core/DataPath.hpp"
#include "occ/core/Error.hpp"
#include "occ/io/Files.hpp"
#include "occ/io/JobScript.hpp"
#include "occ/io/OutputDir.hpp"
#include "occ/pack/Builder.hpp"
#include "occ/pack/Tools.hpp"
#include "occ/viz/Plugin.hpp"
#include "occ/viz/Render.hpp"

namespace occ::cli {

namespace {

namespace fs = std::filesystem;

std::string DefaultRecipe() {
    // Installed beside this program's data, or the source tree's, or the configured prefix's.
    const std::vector<fs::path> candidates = InstalledFirst(
        "packs/occnl-v1.yaml", {fs::path(OCCNL_SOURCE_DIR) / "benchmark/packs/occnl-v1.yaml",
                                fs::path(OCCNL_INSTALL_SHARE_DIR) / "packs/occnl-v1.yaml"});
    for (const fs::path& p : candidates) {
        std::error_code ec;
        if (fs::exists(p, ec)) return p.string();
    }
    return "benchmark/packs/occnl-v1.yaml";
}

struct BuildCli {
    std::string root, out, recipe = DefaultRecipe(), shard;
    std::vector<std::string> variants, sequences;
    int threads = 0;
    bool force = false;
    bool prepare = false;
    bool allow_shifted_voxels = false;
    ClassesOption classes;
};

void RunBuild(BuildCli& o) {
    pack::BuildOptions opt;
    if (!o.shard.empty()) {
        try {
            std::tie(opt.shard_index, opt.shard_count) = pack::ParseShard(o.shard);
        } catch (const Error& e) {
            throw CLI::ValidationError(e.what());
        }
    }
    const pack::Recipe recipe = pack::LoadRecipe(o.recipe);
    opt.variants = o.variants;
    opt.sequences = o.sequences;
    opt.threads = o.threads;
    opt.force = o.force;
    opt.prepare_only = o.prepare;
    opt.allow_shifted_voxels = o.allow_shifted_voxels;
    std::unique_ptr<Progress> bar;
    opt.on_progress = [&](int done, int total, const std::string& what) {
        if (!bar) bar = std::make_unique<Progress>("pack " + recipe.Label(), total);
        bar->Update(done, what);
    };
    const pack::BuildSummary s = pack::BuildPack(o.root, o.out, recipe, o.classes.Get(), opt);
    if (bar) bar->Finish();
    if (o.prepare) {
        std::printf(
            "pack %s: inputs checked, sources hashed in %.1f s (cached in %s), ready for "
            "its shards\n",
            recipe.Label().c_str(), s.fingerprint_seconds, o.out.c_str());
        return;
    }
    std::printf(
        "pack %s: %d frames (%d files built, %d reused after verification) in %.1f s (source "
        "fingerprint %.1f s)\n",
        recipe.Label().c_str(), s.units, s.built, s.reused, s.seconds, s.fingerprint_seconds);
    if (s.complete) {
        std::printf("complete: pack id %s, manifest %s/manifest.json\n", s.pack_id.c_str(),
                    o.out.c_str());
    } else {
        std::printf(
            "shard %s done; the pack is complete once every shard has run (or run again without "
            "--shard)\n",
            o.shard.c_str());
    }
}

struct PlanCli {
    BuildCli build;
    std::string to, scheduler = "slurm";
    int shards = 4;
    io::TaskResources task;
    std::vector<std::string> sbatch;
    bool force = false;
};

// The same build as `occnl pack build`, as N shard tasks and a merge step (docs/scale-out.md).
void RunPlan(PlanCli& o) {
    const io::Scheduler scheduler = io::ParseScheduler(o.scheduler);
    const pack::Recipe recipe = pack::LoadRecipe(o.build.recipe);  // checked before any script
    std::error_code ec;
    if (!fs::is_directory(o.build.root, ec))
        Fail(o.build.root, ": not a directory (the SemanticKITTI root)");
    const fs::path self = io::SelfExecutable();
    const auto abs = [](const std::string& p) {
        return fs::absolute(p).lexically_normal().string();
    };
    std::vector<std::string> common = {self.string(),      "pack",           "build",
                                       abs(o.build.root),  abs(o.build.out), "--recipe",
                                       abs(o.build.recipe)};
    const auto joined = [](const std::vector<std::string>& v) {
        std::string s;
        for (const std::string& x : v) s += (s.empty() ? "" : ",") + x;
        return s;
    };
    if (!o.build.variants.empty())
        common.insert(common.end(), {"--variants", joined(o.build.variants)});
    if (!o.build.sequences.empty())
        common.insert(common.end(), {"--sequences", joined(o.build.sequences)});
    if (!o.build.classes.path.empty())
        common.insert(common.end(), {"--classes", abs(o.build.classes.path)});
    if (o.build.force) common.push_back("--force");
    if (o.build.allow_shifted_voxels) common.push_back("--allow-shifted-voxels");
    io::JobPlan plan;
    plan.name = "occnl-pack";
    plan.what = Str("pack ", recipe.Label(), " of ", abs(o.build.root), " into ", abs(o.build.out),
                    " in ", o.shards, " shards");
    plan.workdir = fs::current_path();
    plan.task = o.task;
    plan.merge_resources = o.task;
    plan.sbatch = o.sbatch;
    for (int i = 0; i < o.shards; ++i) {
        std::vector<std::string> words = common;
        words.insert(words.end(),
                     {"--shard", Str(i, "/", o.shards), "--threads", Str(o.task.cpus)});
        plan.tasks.push_back(io::CommandLine(words));
    }
    // First, once: the checks and the source hashes (cached in OUT), so that the shards do not
    // each hash the whole dataset.
    {
        std::vector<std::string> words = common;
        words.insert(words.end(), {"--prepare", "--threads", Str(o.task.cpus)});
        plan.prepare = io::CommandLine(words);
    }
    // The merge: a build without --shard writes the manifest if no shard could (it reuses every
    // frame after verifying it), then the whole pack is checked against it.
    std::vector<std::string> merge = common;
    merge.insert(merge.end(), {"--threads", Str(o.task.cpus)});
    plan.merge = io::CommandLine(merge) + " && " +
                 io::CommandLine({self.string(), "pack", "verify", abs(o.build.out), "--threads",
                                  Str(o.task.cpus)});
    io::WriteJobPlan(plan, scheduler, o.to, {o.build.root, o.build.out}, o.force);
    std::printf("%s: %d shard tasks and the merge step for %s (%s)\n", o.to.c_str(), o.shards,
                o.scheduler.c_str(), plan.what.c_str());
    if (scheduler == io::Scheduler::kSlurm)
        std::printf("submit: %s/submit.sh   (--wait to wait for the merge)\n", o.to.c_str());
    else
        std::printf("run every line of %s/tasks.sh (anywhere, in any order), then %s/merge.sh\n",
                    o.to.c_str(), o.to.c_str());
}

void RunVerify(const std::string& dir, int threads) {
    const pack::VerifyReport r = pack::VerifyPack(dir, threads);
    for (const pack::VerifyProblem& p : r.problems)
        std::fprintf(stderr, "occnl: problem: %s: %s\n", p.file.c_str(), p.what.c_str());
    if (!r.problems.empty()) {
        Fail(dir, ": ", r.problems.size(), " problem", r.problems.size() == 1 ? "" : "s",
             " (first: ", r.problems[0].file, ": ", r.problems[0].what, ")");
    }
    std::printf("%s: OK, %d frame files, %.1f MB, every hash and count agrees with the manifest\n",
                dir.c_str(), r.frames_checked, static_cast<double>(r.bytes) * 1e-6);
}

std::string Percent(std::int64_t part, std::int64_t whole) {
    char buf[32];
    std::snprintf(
        buf, sizeof buf, "%.3f %%",
        whole == 0 ? 0.0 : 100.0 * static_cast<double>(part) / static_cast<double>(whole));
    return buf;
}

void RunInfo(const std::string& dir, const ClassTable& classes) {
    const pack::Pack p = pack::Pack::Open(dir);
    pack::CheckClassTable(p, classes);
    const pack::Manifest& m = p.GetManifest();
    std::printf("pack        %s\nrecipe      %s (%s), seed %llu, rng %s\ngrid        %s\n",
                m.pack_id.c_str(), m.recipe.Label().c_str(), m.recipe.source.c_str(),
                static_cast<unsigned long long>(m.recipe.seed), labels::kNoiseRngName,
                m.recipe.grid.Describe().c_str());
    std::printf("source      %llu files, %.1f MB, sha256 %s\ntool        %s\n\n",
                static_cast<unsigned long long>(m.source_files),
                static_cast<double>(m.source_bytes) * 1e-6, m.source_fingerprint.c_str(),
                m.tool.c_str());
    std::printf("%-16s %-11s %7s %10s %10s  %s\n", "variant", "kind", "frames", "MB", "KB/frame",
                "details");
    for (const pack::VariantEntry& v : m.variants) {
        const double frames = static_cast<double>(std::max<std::size_t>(1, v.NumFrames()));
        std::string details;
        std::string seqs;
        for (const auto& [s, f] : v.frames) seqs += (seqs.empty() ? "" : ",") + s;
        if (v.spec.kind == pack::VariantKind::kAsymmetric) {
            details = Str("eta ", v.spec.rate, ": realised ",
                          Percent(v.noise.occupied_flipped, v.noise.occupied), " of occupied, ",
                          Percent(v.noise.empty_flipped, v.noise.empty), " of empty; ");
        } else if (v.spec.kind == pack::VariantKind::kTrailing) {
            details = "preset " + v.spec.preset + "; ";
        }
        std::printf("%-16s %-11s %7zu %10.1f %10.1f  %ssequences %s\n", v.spec.name.c_str(),
                    pack::ToString(v.spec.kind), v.NumFrames(), static_cast<double>(v.bytes) * 1e-6,
                    static_cast<double>(v.bytes) / frames / 1024.0, details.c_str(), seqs.c_str());
    }
    std::printf("\nvoxels per class (all frames):\n%-16s", "variant");
    for (int c = 0; c <= 20; ++c)
        std::printf(" %9s", c == ClassTable::kNumTrain ? "ignored"
                                                       : classes.TrainName(c).substr(0, 9).c_str());
    std::printf("\n");
    for (const pack::VariantEntry& v : m.variants) {
        std::printf("%-16s", v.spec.name.c_str());
        for (const std::int64_t n : v.counts) std::printf(" %9lld", static_cast<long long>(n));
        std::printf("\n");
    }
}

// A transition matrix (slots 0..19 and 20 = ignored) as row-normalised percentages, the voxels
// that changed, the largest changes, and with `raw` the counts themselves.
void PrintTransitions(const pack::TransitionCounts& t, const ClassTable& classes, bool raw) {
    const auto name = [&](std::size_t c) {
        return c == ClassTable::kNumTrain ? std::string("ignored")
                                          : classes.TrainName(static_cast<int>(c));
    };
    std::printf("row-normalised transition rates in %%%s\n%-14s", raw ? " (raw counts below)" : "",
                "");
    for (std::size_t c = 0; c < pack::kCountSlots; ++c) std::printf(" %6.6s", name(c).c_str());
    std::printf("\n");
    std::int64_t changed = 0, total = 0;
    std::vector<std::tuple<std::int64_t, std::size_t, std::size_t>> moves;
    for (std::size_t x = 0; x < pack::kCountSlots; ++x) {
        std::int64_t row = 0;
        for (const std::int64_t n : t[x]) row += n;
        total += row;
        std::printf("%-14.14s", name(x).c_str());
        for (std::size_t y = 0; y < pack::kCountSlots; ++y) {
            if (y != x) {
                changed += t[x][y];
                const bool evaluated = x < ClassTable::kNumTrain && y < ClassTable::kNumTrain;
                if (evaluated && t[x][y] > 0) moves.emplace_back(t[x][y], x, y);
            }
            if (row == 0)
                std::printf(" %6s", "-");
            else
                std::printf(" %6.2f",
                            100.0 * static_cast<double>(t[x][y]) / static_cast<double>(row));
        }
        std::printf("\n");
    }
    std::printf(
        "changed voxels: %lld of %lld (%.4f %%)\n", static_cast<long long>(changed),
        static_cast<long long>(total),
        total == 0 ? 0.0 : 100.0 * static_cast<double>(changed) / static_cast<double>(total));
    std::sort(moves.begin(), moves.end(), [](const auto& p, const auto& q) { return p > q; });
    std::int64_t evaluated_changed = 0;
    for (const auto& move : moves) evaluated_changed += std::get<0>(move);
    if (!moves.empty()) std::printf("largest changes of evaluated voxels:");
    for (std::size_t i = 0; i < moves.size() && i < 5; ++i) {
        const auto& [n, x, y] = moves[i];
        std::printf("%s %s -> %s %lld (%.1f %%)", i == 0 ? "" : ",", name(x).c_str(),
                    name(y).c_str(), static_cast<long long>(n),
                    100.0 * static_cast<double>(n) / static_cast<double>(evaluated_changed));
    }
    if (!moves.empty()) std::printf("\n");
    if (!raw) return;
    std::printf("counts:\n");
    for (std::size_t x = 0; x < pack::kCountSlots; ++x) {
        for (std::size_t y = 0; y < pack::kCountSlots; ++y)
            std::printf("%s%lld", y ? " " : "", static_cast<long long>(t[x][y]));
        std::printf("\n");
    }
}

void RunDiff(const std::string& a, const std::string& b, int threads, const ClassTable& classes) {
    const auto [pa, va] = pack::ParseVariantRef(a);
    const auto [pb, vb] = pack::ParseVariantRef(b);
    const pack::Pack A = pack::Pack::Open(pa);
    const pack::Pack B = pack::Pack::Open(pb);
    pack::CheckClassTable(A, classes);
    pack::CheckClassTable(B, classes);
    const pack::Transition t = pack::DiffVariants(A, va, B, vb, threads);
    std::printf("%s (rows) -> %s (columns): %d common frames", va.c_str(), vb.c_str(), t.frames);
    if (t.only_a + t.only_b > 0)
        std::printf(" (%d only in %s, %d only in %s)", t.only_a, va.c_str(), t.only_b, vb.c_str());
    std::printf("\n");
    PrintTransitions(t.counts, classes, true);
}

// pack stats --transitions: each noisy variant's refined -> noisy matrix per split, printed, and
// with `out` written as transitions.json, VARIANT.SPLIT.csv and a log-scale VARIANT.SPLIT.png.
void RunTransitions(const std::string& dir, std::vector<std::string> variants,
                    const std::string& out, bool force, int threads, const ClassTable& classes) {
    const pack::Pack p = pack::Pack::Open(dir);
    pack::CheckClassTable(p, classes);
    const pack::Manifest& m = p.GetManifest();
    if (variants.empty())
        for (const pack::VariantEntry& v : m.variants)
            if (pack::IsNoisy(v.spec)) variants.push_back(v.spec.name);
    if (variants.empty()) Fail(dir, ": pack ", m.pack_id, " has no noisy variant");
    std::vector<std::string> files;
    for (const std::string& v : variants) {
        if (!pack::IsNoisy(m.Variant(v).spec))
            Fail(dir, ": ", v, " is the clean side of the transitions, not a noisy variant");
        for (const char* split : {"train", "valid"}) {
            files.push_back(v + "." + std::string(split) + ".csv");
            files.push_back(v + "." + std::string(split) + ".png");
        }
    }
    const io::OutputKind kind{"occnl pack stats --transitions-out", "transitions.json", {}, files};
    if (!out.empty()) {
        io::CheckOutput(out, kind, {dir}, force);
        viz::LoadVizPlugin();  // the heat maps: fail before anything is written
    }
    const auto name = [&](std::size_t c) {
        return c == ClassTable::kNumTrain ? std::string("ignored")
                                          : classes.TrainName(static_cast<int>(c));
    };
    nlohmann::json all = {{"format", "occnl-pack-transitions"},
                          {"pack_id", m.pack_id},
                          {"clean_variant", "refined"},
                          {"layout",
                           "matrix[clean][noisy], train ids 0..19, over the voxels evaluated on "
                           "both sides; clean_only / noisy_only: per class, ignored on the other "
                           "side"},
                          {"variants", nlohmann::json::object()}};
    std::map<std::string, pack::TransitionCounts> tables;  // "VARIANT.SPLIT"
    for (const std::string& v : variants) {
        bool computed = false;
        const auto per_split = pack::VariantTransitions(p, v, threads, &computed);
        for (const auto& [split, t] : per_split) {
            std::int64_t both = 0, clean_only = 0, noisy_only = 0;
            for (std::size_t a = 0; a + 1 < pack::kCountSlots; ++a) {
                for (std::size_t b = 0; b + 1 < pack::kCountSlots; ++b) both += t[a][b];
                clean_only += t[a][pack::kCountSlots - 1];
                noisy_only += t[pack::kCountSlots - 1][a];
            }
            std::printf(
                "\n%s, %s split: refined (rows) -> %s (columns); %lld voxels evaluated on both "
                "sides, %lld only in refined, %lld only in %s%s\n",
                v.c_str(), split.c_str(), v.c_str(), static_cast<long long>(both),
                static_cast<long long>(clean_only), static_cast<long long>(noisy_only), v.c_str(),
                computed ? " (counted from the frames: the manifest predates recorded transitions)"
                         : "");
            PrintTransitions(t, classes, false);
            nlohmann::json j = nlohmann::json::parse(pack::TransitionJsonText(t));
            j["counted_from_frames"] = computed;
            all["variants"][v][split] = j;
            tables[v + "." + split] = t;
        }
    }
    if (out.empty()) return;
    WriteStaged(out, kind, {dir}, force, [&](const fs::path& stage) {
        for (const auto& [key, t] : tables) {
            std::string csv = "clean/noisy";
            for (std::size_t b = 0; b < pack::kCountSlots; ++b) csv += "," + name(b);
            csv += "\n";
            for (std::size_t a = 0; a < pack::kCountSlots; ++a) {
                csv += name(a);
                for (std::size_t b = 0; b < pack::kCountSlots; ++b)
                    csv += "," + std::to_string(t[a][b]);
                csv += "\n";
            }
            io::WriteAtomic(stage / (key + ".csv"), csv);
            std::vector<std::string> labels;
            std::vector<std::vector<double>> counts;
            for (std::size_t a = 0; a + 1 < pack::kCountSlots; ++a) {
                labels.push_back(name(a));
                counts.emplace_back();
                for (std::size_t b = 0; b + 1 < pack::kCountSlots; ++b)
                    counts.back().push_back(static_cast<double>(t[a][b]));
            }
            const std::string variant = key.substr(0, key.rfind('.'));
            viz::PlotHeatmap(labels, labels, counts, "refined", variant,
                             "OccNL " + m.pack_id + ": " + key + " voxel transitions",
                             stage / (key + ".png"));
        }
        io::WriteAtomic(stage / "transitions.json", all.dump(1) + "\n");
    });
    std::printf("\ntransitions: %s/transitions.json and %zu CSV / PNG pairs\n", out.c_str(),
                tables.size());
}

void RunStats(const std::string& dir, std::vector<std::string> variants, const std::string& plot,
              bool force, const ClassTable& classes) {
    if (!plot.empty()) {
        io::CheckFileOutput(plot, {dir}, force);
        viz::LoadVizPlugin();
    }
    const pack::Pack p = pack::Pack::Open(dir);
    pack::CheckClassTable(p, classes);
    const pack::Manifest& m = p.GetManifest();
    if (variants.empty()) {
        // The paper's figure: one series per noise rate.
        for (const pack::VariantEntry& v : m.variants) {
            if (v.spec.kind == pack::VariantKind::kAsymmetric) variants.push_back(v.spec.name);
        }
        if (variants.empty()) {
            for (const pack::VariantEntry& v : m.variants) variants.push_back(v.spec.name);
        }
    }
    std::vector<std::pair<std::string, pack::ClassCounts>> series;
    for (const std::string& name : variants) series.emplace_back(name, m.Variant(name).counts);
    std::printf("fraction of evaluated voxels per class (%%), pack %s\n%-20s", m.pack_id.c_str(),
                "class");
    for (const auto& [name, c] : series) std::printf(" %14s", name.c_str());
    std::printf("\n");
    for (int c = 0; c < ClassTable::kNumTrain; ++c) {
        std::printf("%2d %-17s", c, classes.TrainName(c).c_str());
        for (const auto& [name, counts] : series) {
            std::int64_t total = 0;
            for (int k = 0; k < ClassTable::kNumTrain; ++k)
                total += counts[static_cast<std::size_t>(k)];
            std::printf(" %14.6f",
                        total == 0
                            ? 0.0
                            : 100.0 * static_cast<double>(counts[static_cast<std::size_t>(c)]) /
                                  static_cast<double>(total));
        }
        std::printf("\n");
    }
    if (!plot.empty()) {
        viz::PlotClassDistribution(
            series, classes, plot,
            "OccNL " + m.recipe.Label() + ": class distribution per variant");
        std::printf("figure: %s\n", plot.c_str());
    }
}

}  // namespace

void RegisterPack(CLI::App& app) {
    CLI::App* pack =
        app.add_subcommand("pack", "Build, verify, inspect, compare and export OccNL label packs");
    pack->require_subcommand(1);

    auto b = std::make_shared<BuildCli>();
    CLI::App* build = pack->add_subcommand(
        "build", "Build the variants of a pack recipe from a SemanticKITTI tree");
    build
        ->add_option("KITTI_ROOT", b->root,
                     "Dataset root (holding sequences/XX with velodyne, labels, voxels)")
        ->required();
    build->add_option("OUT_DIR", b->out, "The pack directory (a killed build resumes here)")
        ->required();
    build->add_option("--recipe", b->recipe, "Pack recipe YAML")->capture_default_str();
    build
        ->add_option("--variants", b->variants,
                     "Only these variants (noisy ones bring refined along)")
        ->delimiter(',');
    build->add_option("--sequences", b->sequences, "Only these sequences")->delimiter(',');
    build->add_option("--shard", b->shard,
                      "I/N: build every N-th frame starting at I (shards may share OUT_DIR)");
    build
        ->add_option("--threads", b->threads,
                     "Threads (0 = all cores); the bytes do not depend on it")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    AddForce(build, b->force, "build.json; a build of the same recipe and source always resumes");
    build->add_flag(
        "--prepare", b->prepare,
        "Check the inputs, hash the sources (cached in OUT_DIR) and claim OUT_DIR, then "
        "stop: the first job of a sharded build (occnl pack plan)");
    AddAllowShifted(build, b->allow_shifted_voxels);
    b->classes.AddTo(build);
    build->footer(
        "Example:\n  occnl pack build /data/kitti /data/occnl-v1 --recipe "
        "benchmark/packs/occnl-v1.yaml");
    build->callback([b] { RunBuild(*b); });

    auto pl = std::make_shared<PlanCli>();
    CLI::App* plan = pack->add_subcommand(
        "plan",
        "Write a job script that builds a pack as shard tasks on a cluster (Slurm) or as a "
        "list of commands");
    plan->add_option("KITTI_ROOT", pl->build.root, "Dataset root")->required();
    plan->add_option("OUT_DIR", pl->build.out, "The pack directory the tasks build")->required();
    plan->add_option("--to", pl->to, "Where the scripts go (a new directory)")->required();
    plan->add_option("--scheduler", pl->scheduler, "slurm (a job array) or shell (plain commands)")
        ->check(CLI::IsMember({"slurm", "shell"}))
        ->capture_default_str();
    plan->add_option("--shards", pl->shards, "Tasks (each builds every N-th frame)")
        ->check(CLI::Range(1, 100000))
        ->capture_default_str();
    plan->add_option("--recipe", pl->build.recipe, "Pack recipe YAML")->capture_default_str();
    plan->add_option("--variants", pl->build.variants, "Only these variants")->delimiter(',');
    plan->add_option("--sequences", pl->build.sequences, "Only these sequences")->delimiter(',');
    plan->add_option("--cpus", pl->task.cpus, "CPUs per task (its --threads)")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    pl->task.memory = "4G";
    pl->task.time = "02:00:00";
    plan->add_option("--mem", pl->task.memory, "Memory per task (sbatch --mem)")
        ->capture_default_str();
    plan->add_option("--time", pl->task.time, "Time limit per task (sbatch --time)")
        ->capture_default_str();
    plan->add_option("--partition", pl->task.partition, "Slurm partition");
    plan->add_option("--sbatch", pl->sbatch, "A further sbatch option for every job (repeatable)");
    plan->add_flag("--build-force", pl->build.force, "Pass --force to every build task");
    AddAllowShifted(plan, pl->build.allow_shifted_voxels);
    AddForce(plan, pl->force, "plan.json");
    pl->build.classes.AddTo(plan);
    plan->footer(
        "Example:\n  occnl pack plan /data/kitti /data/occnl-v1 --shards 32 --to jobs/pack\n"
        "  jobs/pack/submit.sh");
    plan->callback([pl] { RunPlan(*pl); });

    auto verify_dir = std::make_shared<std::string>();
    auto verify_threads = std::make_shared<int>(0);
    CLI::App* verify =
        pack->add_subcommand("verify", "Check every file of a pack against its manifest");
    verify->add_option("DIR", *verify_dir, "Pack directory")->required();
    verify->add_option("--threads", *verify_threads, "Threads (0 = all cores)")
        ->check(CLI::NonNegativeNumber);
    verify->callback([verify_dir, verify_threads] { RunVerify(*verify_dir, *verify_threads); });

    auto info_dir = std::make_shared<std::string>();
    auto info_classes = std::make_shared<ClassesOption>();
    CLI::App* info = pack->add_subcommand(
        "info", "What a pack holds: id, recipe, source, variants, noise rates, classes");
    info->add_option("DIR", *info_dir, "Pack directory")->required();
    info_classes->AddTo(info);
    info->callback([info_dir, info_classes] { RunInfo(*info_dir, info_classes->Get()); });

    auto diff_a = std::make_shared<std::string>();
    auto diff_b = std::make_shared<std::string>();
    auto diff_threads = std::make_shared<int>(0);
    auto diff_classes = std::make_shared<ClassesOption>();
    CLI::App* diff = pack->add_subcommand(
        "diff", "Transition matrix between two variants (e.g. clean vs noisy)");
    diff->add_option("A", *diff_a, "PACK:VARIANT or PACK/VARIANT")->required();
    diff->add_option("B", *diff_b, "PACK:VARIANT or PACK/VARIANT")->required();
    diff->add_option("--threads", *diff_threads, "Threads (0 = all cores)")
        ->check(CLI::NonNegativeNumber);
    diff_classes->AddTo(diff);
    diff->footer("Example:\n  occnl pack diff /data/occnl-v1/refined /data/occnl-v1/asym-50");
    diff->callback([=] { RunDiff(*diff_a, *diff_b, *diff_threads, diff_classes->Get()); });

    struct StatsCli {
        std::string dir, plot, transitions_out;
        std::vector<std::string> variants;
        bool force = false, transitions = false;
        int threads = 0;
        ClassesOption classes;
    };
    auto st = std::make_shared<StatsCli>();
    CLI::App* stats = pack->add_subcommand(
        "stats", "Class distribution per variant, and the paper's figure of it");
    stats->add_option("DIR", st->dir, "Pack directory")->required();
    stats->add_option("--plot", st->plot,
                      "Write the figure (log-scale voxel frequency per class) as PNG");
    stats
        ->add_option("--variants", st->variants,
                     "Series to show (default: the asymmetric-noise variants)")
        ->delimiter(',');
    stats->add_flag("--transitions", st->transitions,
                    "Each noisy variant's refined -> noisy transition matrix per split");
    stats->add_option("--transitions-out", st->transitions_out,
                      "With --transitions: write transitions.json, VARIANT.SPLIT.csv and a "
                      "log-scale heat map VARIANT.SPLIT.png into this directory (all at once)");
    stats
        ->add_option("--threads", st->threads,
                     "Threads for a pack whose manifest has no transitions (0 = all cores)")
        ->check(CLI::NonNegativeNumber);
    stats->add_flag("--force", st->force,
                    "Replace the PNG, or an earlier --transitions-out directory");
    st->classes.AddTo(stats);
    stats->footer(
        "Examples:\n  occnl pack stats /data/occnl-v1 --plot class-distribution.png\n"
        "  occnl pack stats /data/occnl-v1 --transitions --variants asym-50,trail-severe "
        "--transitions-out transitions/");
    stats->callback([st] {
        if (!st->transitions_out.empty() && !st->transitions)
            throw CLI::ValidationError("--transitions-out", "needs --transitions");
        if (st->transitions && !st->plot.empty())
            throw CLI::ValidationError("--plot",
                                       "is the class-distribution figure; not with --transitions");
        if (st->transitions)
            RunTransitions(st->dir, st->variants, st->transitions_out, st->force, st->threads,
                           st->classes.Get());
        else
            RunStats(st->dir, st->variants, st->plot, st->force, st->classes.Get());
    });

    struct ExportCli {
        std::string dir, out, layout = "semantickitti", variant = "refined", dataset;
        std::vector<std::string> sequences;
        bool force = false;
        ClassesOption classes;
    };
    auto e = std::make_shared<ExportCli>();
    CLI::App* exp = pack->add_subcommand(
        "export", "Write a variant in SemanticKITTI's voxel layout for existing loaders");
    exp->add_option("DIR", e->dir, "Pack directory")->required();
    exp->add_option("OUT", e->out, "Output root (OUT/sequences/XX/voxels/)")->required();
    exp->add_option("--layout", e->layout,
                    "semantickitti: ignored voxels as raw 0 + .invalid (LMSCNet, MonoScene, "
                    "ProtoOcc); scpnet: as raw 1 + .invalid, for loaders that read only .label "
                    "(SCPNet)")
        ->check(CLI::IsMember({"semantickitti", "scpnet"}))
        ->capture_default_str();
    exp->add_option("--variant", e->variant, "Variant to export")->capture_default_str();
    exp->add_option("--dataset", e->dataset,
                    "Also copy each frame's .bin input and .occluded from this dataset");
    exp->add_option("--sequences", e->sequences, "Only these sequences")->delimiter(',');
    AddForce(exp, e->force, "export.json, in each sequence's voxels/");
    e->classes.AddTo(exp);
    exp->callback([e] {
        const pack::Pack p = pack::Pack::Open(e->dir);
        pack::CheckClassTable(p, e->classes.Get());
        const int n =
            pack::ExportSemanticKitti(p, e->variant, e->out, e->classes.Get(), e->dataset,
                                      e->sequences, e->force, pack::ParseExportLayout(e->layout));
        std::printf("exported %d frames of %s (%s, %s layout) to %s/sequences/XX/voxels\n", n,
                    e->variant.c_str(), p.GetManifest().pack_id.c_str(), e->layout.c_str(),
                    e->out.c_str());
    });
}

}  // namespace occ::cli
