#include "occ/eval/Evaluator.hpp"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cstdio>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>

#include "common/GridJson.hpp"
#include "occ/core/Stopwatch.hpp"
#include "occ/core/Version.hpp"
#include "occ/io/Files.hpp"

namespace occ::eval {

fs::path PredictionPath(const fs::path& pred_root, const FrameKey& key) {
    return pred_root / "sequences" / key.sequence / "predictions" /
           (io::FrameName(key.frame) + ".label");
}

namespace {

bool IsFrameName(const std::string& stem) {
    return stem.size() == 6 && std::all_of(stem.begin(), stem.end(), [](char c) {
               return std::isdigit(static_cast<unsigned char>(c)) != 0;
           });
}

std::string Where(const fs::path& path) { return io::ShortPath(path); }

SubmissionProblem Problem(const std::string& sequence, int frame, const fs::path& file,
                          std::string what) {
    SubmissionProblem p;
    p.key.sequence = sequence;
    p.key.frame = frame;
    p.file = Where(file);
    p.what = std::move(what);
    return p;
}

// What AccumulateRaw found wrong in a frame, with counts: "300 x2" for values that are not raw
// ids, "1 (outlier) x523" for ignored ids on evaluated voxels.
std::string BadValues(const std::uint16_t* pred, const std::uint8_t* target, std::size_t n,
                      const EvalLut& lut, const ClassTable& classes) {
    std::map<std::uint16_t, std::int64_t> unknown;
    std::map<std::uint16_t, std::int64_t> ignored;
    for (std::size_t v = 0; v < n; ++v) {
        const std::uint8_t p = lut[pred[v]];
        if (p == EvalLut::kUnknown)
            ++unknown[pred[v]];
        else if (p >= kNumClasses && target[v] != kNotEvaluated)
            ++ignored[pred[v]];
    }
    const auto list = [&](const std::map<std::uint16_t, std::int64_t>& values) {
        std::string out;
        int listed = 0;
        for (const auto& [value, count] : values) {
            if (listed == 6) {
                out += Str(", and ", values.size() - 6, " more");
                break;
            }
            if (listed++ > 0) out += ", ";
            out += Str(value, classes.IsKnown(value) ? " (" + classes.Raw(value).name + ")" : "",
                       " x", count);
        }
        return out;
    };
    std::string out;
    if (!unknown.empty()) out = "values that are not raw ids: " + list(unknown);
    if (!ignored.empty()) {
        out += Str(out.empty() ? "" : "; ",
                   "ignored classes predicted on evaluated voxels: ", list(ignored));
    }
    return out;
}

std::string Summary(const std::vector<SubmissionProblem>& problems, int total,
                    const fs::path& pred_root) {
    std::set<FrameKey> frames;
    for (const SubmissionProblem& p : problems) frames.insert(p.key);
    std::string first;
    for (std::size_t i = 0; i < std::min<std::size_t>(3, problems.size()); ++i) {
        if (i > 0) first += "; ";
        first += problems[i].file + ": " + problems[i].what;
    }
    if (problems.size() > 3) first += Str("; and ", problems.size() - 3, " more");
    return Str("submission ", pred_root.string(), ": ", problems.size(), " problem",
               problems.size() == 1 ? "" : "s", " in ", frames.size(), " of ", total, " frames (",
               first, "); nothing was scored (--allow-partial scores the rest)");
}

}  // namespace

std::vector<SubmissionProblem> CheckSubmissionLayout(const GroundTruth& gt,
                                                     const fs::path& pred_root,
                                                     std::vector<std::string>& notes) {
    std::error_code ec;
    const fs::path seq_root = pred_root / "sequences";
    if (!fs::is_directory(seq_root, ec)) {
        Fail(pred_root.string(),
             ": no sequences/ directory (a submission is PRED/sequences/XX/predictions/"
             "NNNNNN.label, uint16 raw ids)");
    }
    const std::size_t expected = 2 * static_cast<std::size_t>(gt.Grid().NumVoxels());
    std::map<std::string, std::vector<int>> gt_frames;
    for (const FrameKey& k : gt.Frames()) gt_frames[k.sequence].push_back(k.frame);

    std::vector<SubmissionProblem> problems;
    for (const auto& [seq, frames] : gt_frames) {
        const fs::path dir = seq_root / seq / "predictions";
        std::set<int> have;
        if (fs::is_directory(dir, ec)) {
            for (const fs::directory_entry& e : fs::directory_iterator(dir, ec)) {
                if (e.path().extension() != ".label") continue;
                const std::string stem = e.path().stem().string();
                if (!IsFrameName(stem)) {
                    problems.push_back(Problem(seq, -1, e.path(), "not a six-digit frame name"));
                    continue;
                }
                have.insert(std::stoi(stem));
            }
        } else {
            notes.push_back(Str(Where(dir), ": no such directory"));
        }
        const std::set<int> want(frames.begin(), frames.end());
        bool mismatch = false;
        for (const int f : frames) {
            const fs::path path = PredictionPath(pred_root, {seq, f});
            if (have.count(f) == 0) {
                problems.push_back(Problem(seq, f, path, "missing"));
                mismatch = true;
                continue;
            }
            const auto size = fs::file_size(path, ec);
            if (ec) {
                problems.push_back(Problem(seq, f, path, "cannot read (" + ec.message() + ")"));
            } else if (size != expected) {
                problems.push_back(
                    Problem(seq, f, path,
                            Str(size, " bytes, expected ", expected, " (uint16 per voxel of ",
                                gt.Grid().Describe(), ")")));
            }
        }
        for (const int f : have) {
            if (want.count(f) == 0) {
                problems.push_back(Problem(seq, f, PredictionPath(pred_root, {seq, f}),
                                           "extra frame: no ground truth"));
                mismatch = true;
            }
        }
        if (mismatch && !have.empty()) {
            for (int s = 0; s <= 21; ++s) {
                const std::string other = io::FrameName(s).substr(4);
                if (other == seq) continue;
                const std::vector<int> theirs = gt.FramesOfSequence(other);
                if (!theirs.empty() && std::set<int>(theirs.begin(), theirs.end()) == have) {
                    notes.push_back(Str(Where(dir), " holds exactly the frames of sequence ", other,
                                        ": are the sequences mixed up?"));
                }
            }
        }
    }
    for (const fs::directory_entry& e : fs::directory_iterator(seq_root, ec)) {
        const std::string name = e.path().filename().string();
        if (e.is_directory() && gt_frames.count(name) == 0) {
            notes.push_back(Str(Where(e.path()), ": not evaluated (not among the sequences)"));
        }
    }
    std::sort(problems.begin(), problems.end(),
              [](const SubmissionProblem& a, const SubmissionProblem& b) {
                  return a.key == b.key ? a.file < b.file : a.key < b.key;
              });
    return problems;
}

EvalReport Evaluate(const GroundTruth& gt, const fs::path& pred_root, const ClassTable& classes,
                    const EvalOptions& options) {
    const Stopwatch clock;
    EvalReport report;
    report.frames_total = static_cast<int>(gt.Frames().size());
    // Layout problems do not stop the value checks of the other frames: one run lists every
    // problem of the submission, both kinds together.
    std::vector<SubmissionProblem> problems = CheckSubmissionLayout(gt, pred_root, report.notes);
    std::set<FrameKey> broken;
    for (const SubmissionProblem& p : problems) broken.insert(p.key);
    std::vector<FrameKey> todo;
    for (const FrameKey& k : gt.Frames()) {
        if (broken.count(k) == 0) todo.push_back(k);
    }

    const auto n = static_cast<std::size_t>(gt.Grid().NumVoxels());
    const EvalLut lut(classes);
    struct Local {
        ConfusionMatrix conf;
        FrameBuffers buffers;
        int frames = 0;
    };
    tbb::enumerable_thread_specific<Local> locals;
    std::mutex mutex;
    std::vector<SubmissionProblem> value_problems;
    int done = 0;
    tbb::task_arena arena(options.threads > 0 ? options.threads : tbb::task_arena::automatic);
    arena.execute([&] {
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, todo.size(), 1), [&](const auto& r) {
            Local& local = locals.local();
            for (std::size_t t = r.begin(); t < r.end(); ++t) {
                const FrameKey& key = todo[t];
                const fs::path path = PredictionPath(pred_root, key);
                std::string problem;
                ConfusionMatrix frame;
                std::int64_t bad = 0;
                // The prediction read in step with the target's pieces; a broken ground truth
                // throws out of StreamTarget (an error of the run), a prediction that changed
                // since the layout check is a problem of the submission.
                std::optional<io::ExactReader> pred;
                try {
                    pred.emplace(path, 2 * n, "uint16 raw id per voxel");
                } catch (const Error& e) {
                    problem = e.what();
                    gt.LoadTarget(key, local.buffers);  // the ground truth is still checked
                }
                if (pred) {
                    gt.StreamTarget(
                        key, local.buffers,
                        [&](const std::uint8_t* target, std::size_t, std::size_t count) {
                            if (!problem.empty()) return;
                            const std::uint8_t* p = nullptr;
                            try {
                                p = pred->Next(local.buffers.pred, 2 * count);
                            } catch (const Error& e) {
                                problem = e.what();
                                return;
                            }
                            bad += AccumulateRaw(reinterpret_cast<const std::uint16_t*>(p), target,
                                                 count, lut, frame);
                        });
                }
                if (problem.empty() && bad > 0) {  // the whole frame again, to say what is wrong
                    gt.LoadTarget(key, local.buffers);
                    try {
                        io::ReadExactInto(path, 2 * n, "uint16 raw id per voxel",
                                          local.buffers.pred);
                        problem = BadValues(
                            reinterpret_cast<const std::uint16_t*>(local.buffers.pred.data()),
                            local.buffers.target.data(), n, lut, classes);
                    } catch (const Error& e) {
                        problem = e.what();
                    }
                }
                if (problem.empty()) {
                    local.conf.Merge(frame);
                    ++local.frames;
                }
                std::lock_guard<std::mutex> lock(mutex);
                if (!problem.empty())
                    value_problems.push_back(Problem(key.sequence, key.frame, path, problem));
                ++done;
                if (options.on_progress) options.on_progress(done, static_cast<int>(todo.size()));
            }
        });
    });
    for (const Local& l : locals) {
        report.confusion.Merge(l.conf);
        report.frames_scored += l.frames;
    }
    problems.insert(problems.end(), value_problems.begin(), value_problems.end());
    std::sort(problems.begin(), problems.end(),
              [](const SubmissionProblem& a, const SubmissionProblem& b) {
                  return a.key == b.key ? a.file < b.file : a.key < b.key;
              });
    if (!problems.empty() && !options.allow_partial) {
        throw SubmissionError(Summary(problems, report.frames_total, pred_root), problems);
    }
    if (report.frames_scored == 0) {
        Fail("submission ", pred_root.string(), ": none of the ", report.frames_total,
             " frames could be scored");
    }
    report.problems = std::move(problems);
    report.scores = Score(report.confusion);
    report.seconds = clock.Seconds();
    return report;
}

std::string ReportJson(const EvalReport& report, const GroundTruth& gt, const fs::path& pred_root,
                       const ClassTable& classes) {
    nlohmann::json j;
    j["tool"] = ToolString("occnl");
    j["ground_truth"] = gt.Describe();
    j["predictions"] = pred_root.string();
    j["grid"] = detail::GridToJson(gt.Grid());
    std::set<std::string> sequences;
    for (const FrameKey& k : gt.Frames()) sequences.insert(k.sequence);
    j["sequences"] = sequences;
    j["frames_total"] = report.frames_total;
    j["frames_scored"] = report.frames_scored;
    j["voxels_evaluated"] = report.scores.evaluated;
    j["iou_completion"] = report.scores.iou_completion;
    j["precision"] = report.scores.precision;
    j["recall"] = report.scores.recall;
    j["iou_mean"] = report.scores.iou_mean;
    nlohmann::json per_class = nlohmann::json::array();
    for (int c = 0; c < kNumClasses; ++c) {
        const ClassScore& s = report.scores.classes[static_cast<std::size_t>(c)];
        per_class.push_back(
            {{"id", c},
             {"name", c == 0 ? std::string("empty") : OfficialClassName(classes, c)},
             {"iou", s.iou},
             {"tp", s.tp},
             {"fp", s.fp},
             {"fn", s.fn}});
    }
    j["classes"] = per_class;
    nlohmann::json matrix = nlohmann::json::array();
    for (int p = 0; p < kNumClasses; ++p) {
        nlohmann::json row = nlohmann::json::array();
        for (int g = 0; g < kNumClasses; ++g) row.push_back(report.confusion.At(p, g));
        matrix.push_back(row);
    }
    j["confusion"] = {{"layout", "matrix[pred][gt], train ids 0 (empty) .. 19"},
                      {"matrix", matrix}};
    nlohmann::json problems = nlohmann::json::array();
    for (const SubmissionProblem& p : report.problems) {
        problems.push_back({{"sequence", p.key.sequence},
                            {"frame", p.key.frame},
                            {"file", p.file},
                            {"what", p.what}});
    }
    j["skipped"] = problems;
    j["notes"] = report.notes;
    j["class_table"] = classes.Source();
    return j.dump(2) + "\n";
}

std::string ReportTable(const EvalReport& report, const ClassTable& classes) {
    std::string out;
    char line[160];
    std::snprintf(line, sizeof line, "%-22s %8s %14s %14s %14s\n", "class", "IoU %", "TP", "FP",
                  "FN");
    out += line;
    for (int c = 1; c < kNumClasses; ++c) {
        const ClassScore& s = report.scores.classes[static_cast<std::size_t>(c)];
        std::snprintf(line, sizeof line, "%2d %-19s %8.2f %14llu %14llu %14llu\n", c,
                      OfficialClassName(classes, c).c_str(), 100.0 * s.iou,
                      static_cast<unsigned long long>(s.tp), static_cast<unsigned long long>(s.fp),
                      static_cast<unsigned long long>(s.fn));
        out += line;
    }
    std::snprintf(line, sizeof line,
                  "\ncompletion IoU %6.2f %%   precision %6.2f %%   recall %6.2f %%\n"
                  "mIoU           %6.2f %%   (19 classes, absent classes count 0)\n",
                  100.0 * report.scores.iou_completion, 100.0 * report.scores.precision,
                  100.0 * report.scores.recall, 100.0 * report.scores.iou_mean);
    out += line;
    std::snprintf(line, sizeof line, "frames scored  %d of %d, %llu voxels evaluated, %.2f s\n",
                  report.frames_scored, report.frames_total,
                  static_cast<unsigned long long>(report.scores.evaluated), report.seconds);
    out += line;
    return out;
}

}  // namespace occ::eval
