// occnl eval: the official SSC metrics of a submission against voxel labels.
#include <cstdio>
#include <memory>
#include <optional>

#include "ClassesOption.hpp"
#include "Commands.hpp"
#include "OutputOption.hpp"
#include "Progress.hpp"
#include "occ/core/Error.hpp"
#include "occ/eval/Evaluator.hpp"
#include "occ/fusion/VoxelRelease.hpp"
#include "occ/io/Files.hpp"
#include "occ/io/OutputDir.hpp"
#include "occ/pack/Pack.hpp"

namespace occ::cli {

namespace {

namespace fs = std::filesystem;

struct EvalCliOptions {
    std::string dataset;
    std::string predictions;
    std::vector<std::string> sequences = {"08"};
    std::string labels = "voxels";
    std::string pack_variant = "refined";
    std::string output;
    int threads = 0;
    bool allow_partial = false;
    bool force = false;
    bool allow_shifted_voxels = false;
    ClassesOption classes;
};

// --labels voxels: the dataset's voxels/ must not be the pre-2020-08 release (shifted up one
// voxel), checked where the sequence has readable scans; the SSC download alone cannot be checked.
void RefuseShiftedGroundTruth(const EvalCliOptions& opt) {
    for (const std::string& s : opt.sequences) {
        const fs::path dir = fs::path(opt.dataset) / "sequences" / s;
        std::error_code ec;
        if (!fs::is_directory(dir / "velodyne", ec) ||
            !fs::is_regular_file(dir / "poses.txt", ec) ||
            !fs::is_regular_file(dir / "calib.txt", ec) || !fs::is_directory(dir / "voxels", ec))
            continue;
        std::optional<io::KittiSequence> seq;
        try {
            seq = io::KittiSequence::Open(dir);
        } catch (const Error&) {
            continue;  // scans the check cannot read; the voxels are scored without it
        }
        fusion::RefuseShiftedVoxels(*seq, dir / "voxels", opt.allow_shifted_voxels);
    }
}

void PrintProblems(const std::vector<eval::SubmissionProblem>& problems, const char* verb) {
    const std::size_t shown = std::min<std::size_t>(problems.size(), 40);
    for (std::size_t i = 0; i < shown; ++i) {
        std::fprintf(stderr, "occnl: %s %s: %s\n", verb, problems[i].file.c_str(),
                     problems[i].what.c_str());
    }
    if (problems.size() > shown)
        std::fprintf(stderr, "occnl: ... and %zu more\n", problems.size() - shown);
}

void RunEval(EvalCliOptions& opt) {
    // --output is the scores.json path, or a directory to hold scores.json; scores.txt (the
    // official file) goes beside it. Both are checked before the evaluation runs.
    fs::path json = opt.output;
    fs::path dir;
    if (!opt.output.empty()) {
        std::error_code ec;
        if (fs::is_directory(json, ec) || opt.output.back() == '/') json /= "scores.json";
        dir = json.parent_path().empty() ? fs::path(".") : json.parent_path();
        const std::vector<fs::path> inputs = {
            opt.dataset, opt.predictions,
            opt.labels == "voxels" ? fs::path() : fs::path(opt.labels)};
        io::CheckFileOutput(json, inputs, opt.force);
        io::CheckFileOutput(dir / "scores.txt", inputs, opt.force);
    }
    const ClassTable& classes = opt.classes.Get();
    std::unique_ptr<eval::GroundTruth> gt;
    if (opt.labels == "voxels") {
        gt = eval::OpenDatasetVoxels(opt.dataset, opt.sequences, classes);
        RefuseShiftedGroundTruth(opt);  // after the ground truth's own checks
    } else if (pack::IsPack(opt.labels)) {
        pack::CheckClassTable(pack::Pack::Open(opt.labels), classes);
        gt = pack::OpenPackGroundTruth(opt.labels, opt.sequences, opt.pack_variant);
    } else {
        gt = eval::OpenLabelsDir(opt.labels, opt.sequences, opt.dataset, classes);
    }
    std::unique_ptr<Progress> bar;
    eval::EvalOptions options;
    options.threads = opt.threads;
    options.allow_partial = opt.allow_partial;
    options.on_progress = [&](int done, int total) {
        if (!bar) bar = std::make_unique<Progress>("eval", total);
        bar->Update(done);
    };
    eval::EvalReport report;
    try {
        report = eval::Evaluate(*gt, opt.predictions, classes, options);
    } catch (const eval::SubmissionError& e) {
        if (bar) bar->Finish();
        PrintProblems(e.problems(), "problem:");
        throw;
    }
    if (bar) bar->Finish();
    for (const std::string& note : report.notes) std::printf("note: %s\n", note.c_str());
    if (!report.problems.empty()) PrintProblems(report.problems, "skipped");
    std::printf("ground truth   %s\npredictions    %s\n\n", gt->Describe().c_str(),
                opt.predictions.c_str());
    std::printf("%s", eval::ReportTable(report, classes).c_str());
    if (opt.output.empty()) return;
    io::MakeDirectories(dir);
    io::WriteAtomic(json, eval::ReportJson(report, *gt, opt.predictions, classes));
    io::WriteAtomic(dir / "scores.txt", eval::OfficialScoresTxt(report.scores, classes));
    std::printf("wrote %s and %s\n", json.string().c_str(), (dir / "scores.txt").string().c_str());
}

}  // namespace

void RegisterEval(CLI::App& app) {
    auto opt = std::make_shared<EvalCliOptions>();
    CLI::App* cmd =
        app.add_subcommand("eval", "Score SSC predictions with the official SemanticKITTI metric");
    cmd->add_option("--dataset", opt->dataset, "SemanticKITTI root (holding sequences/)")
        ->required();
    cmd->add_option("--predictions", opt->predictions,
                    "Submission root: PRED/sequences/XX/predictions/NNNNNN.label (uint16 raw ids)")
        ->required();
    cmd->add_option("--sequences", opt->sequences, "Sequences to score")
        ->delimiter(',')
        ->capture_default_str();
    cmd->add_option("--labels", opt->labels,
                    "voxels (the dataset's voxels/), an OccNL pack, or a labels directory: "
                    "DIR/sequences/XX/voxels, DIR/XX or DIR")
        ->capture_default_str();
    cmd->add_option("--pack-variant", opt->pack_variant,
                    "With a pack as --labels: the variant to score against")
        ->capture_default_str();
    cmd->add_option("--output", opt->output,
                    "scores.json path (or a directory); scores.txt, the official file, goes beside "
                    "it");
    cmd->add_flag("--force", opt->force, "Replace scores.json / scores.txt when they exist");
    cmd->add_option("--threads", opt->threads, "Threads (0 = all cores)")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    cmd->add_flag("--allow-partial", opt->allow_partial,
                  "Score the good frames of a broken submission and list the skipped ones");
    AddAllowShifted(cmd, opt->allow_shifted_voxels);
    opt->classes.AddTo(cmd);
    cmd->footer(
        "A voxel is evaluated iff its ground truth is not ignored and not invalid; predictions\n"
        "go through the same LUT: raw ids only, and 1, 52, 99 only where nothing is evaluated.\n"
        "Example:\n  occnl eval --dataset /data/kitti --predictions /runs/lmscnet/pred "
        "--sequences 08 --output /runs/lmscnet/scores.json");
    cmd->callback([opt] { RunEval(*opt); });
}

}  // namespace occ::cli
