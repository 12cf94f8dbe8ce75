#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "occ/core/Error.hpp"
#include "occ/eval/Confusion.hpp"
#include "occ/eval/GroundTruth.hpp"
#include "occ/eval/Scores.hpp"

namespace occ::eval {

/// A frame of a submission that cannot be scored, and why.
struct SubmissionProblem {
    FrameKey key;
    std::string file;  ///< the prediction file concerned (as in messages: 08/predictions/...)
    std::string what;  ///< "missing", "extra frame: no ground truth", "N bytes, expected M", ...
};

/// Thrown when a submission has problems and partial scoring was not asked for. what() is one
/// line; problems() has every frame.
class SubmissionError : public Error {
  public:
    SubmissionError(const std::string& message, std::vector<SubmissionProblem> problems)
        : Error(message), problems_(std::move(problems)) {}
    const std::vector<SubmissionProblem>& problems() const { return problems_; }

  private:
    std::vector<SubmissionProblem> problems_;
};

struct EvalOptions {
    int threads = 0;             ///< 0 = all cores; the result does not depend on it
    bool allow_partial = false;  ///< score the good frames of a broken submission
    /// Called after each frame (one thread at a time) with frames done and total.
    std::function<void(int done, int total)> on_progress;
};

struct EvalReport {
    ConfusionMatrix confusion;
    SscScores scores;
    int frames_total = 0;                     ///< ground-truth frames
    int frames_scored = 0;                    ///< frames in the confusion matrix
    std::vector<SubmissionProblem> problems;  ///< frames not scored (only with allow_partial)
    std::vector<std::string> notes;           ///< things worth knowing that are not errors
    double seconds = 0.0;
};

/// PRED_ROOT/sequences/XX/predictions/NNNNNN.label.
fs::path PredictionPath(const fs::path& pred_root, const FrameKey& key);

/// Checks the submission's files against the ground truth without reading them: missing and extra
/// frames, file names, sizes. Adds to `notes` sequences that are not evaluated and hints when a
/// sequence's frames are exactly another sequence's.
std::vector<SubmissionProblem> CheckSubmissionLayout(const GroundTruth& gt,
                                                     const fs::path& pred_root,
                                                     std::vector<std::string>& notes);

/// Scores a submission: layout check, then every frame streamed (memory independent of the number
/// of frames) and its values checked (every value must map to a class 0..19 through the
/// evaluation LUT). Broken frames throw SubmissionError unless options.allow_partial, in which case
/// they are left out and listed in the report.
EvalReport Evaluate(const GroundTruth& gt, const fs::path& pred_root, const ClassTable& classes,
                    const EvalOptions& options = {});

/// The full report as JSON text: scores, per-class counts, the confusion matrix, what was
/// evaluated against what, problems and notes.
std::string ReportJson(const EvalReport& report, const GroundTruth& gt, const fs::path& pred_root,
                       const ClassTable& classes);

/// A readable table of the scores (IoU in percent), as `occnl eval` prints it.
std::string ReportTable(const EvalReport& report, const ClassTable& classes);

}  // namespace occ::eval
