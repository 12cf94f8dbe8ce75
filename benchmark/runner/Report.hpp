#pragma once

// `occnl-bench report`: the paper's tables filled with a results directory's numbers, beside the
// paper's own, as Markdown, HTML and LaTeX; plots; and findings that check each qualitative claim
// of the paper on these numbers (docs/benchmark.md "Reports").
#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "Runs.hpp"
#include "Spec.hpp"
#include "Stats.hpp"

namespace occ::bench {

namespace fs = std::filesystem;

/// One run's numbers, percent; classes by train id 1..19 (index 0 unused), NaN where not printed.
struct RowSample {
    double iou = 0.0, miou = 0.0;
    std::array<double, 20> classes{};
};

/// One (table, row): ours over the seeds it ran, or the paper's one set of numbers. The scalar
/// fields are the means over `samples`; the intervals are Student t-intervals over the seeds
/// (undefined with one sample).
struct RowNumbers {
    double iou = 0.0, miou = 0.0;
    std::array<double, 20> classes{};
    bool has_classes = false;
    std::vector<std::uint64_t> seeds;  ///< ours: the training seed of each sample; paper: empty
    std::vector<RowSample> samples;    ///< one per seed (the paper: one)
    Interval iou_ci, miou_ci;
    std::array<Interval, 20> class_ci{};
};

/// The means and intervals of `samples` (with `seeds`, empty for the paper's numbers).
RowNumbers Summarize(std::vector<std::uint64_t> seeds, std::vector<RowSample> samples,
                     bool has_classes);

/// Looks up a row's numbers; nullptr when the row has none.
using NumbersOf =
    std::function<const RowNumbers*(const std::string& table, const std::string& row)>;

/// A qualitative claim of the paper checked on a set of numbers.
struct Finding {
    std::string claim;     ///< the paper's claim, in its words
    std::string verdict;   ///< holds | does not hold | not resolved at S seeds | not run
    std::string evidence;  ///< the numbers it was decided on
};

/// How a claim is decided. kPoint: on the numbers themselves (the paper's one run per cell).
/// kInterval: each difference the claim makes is taken per seed on the seeds the rows share; the
/// claim holds when every difference's 95 % t-interval lies above zero, does not hold when one
/// lies below zero, and is "not resolved at S seeds" otherwise (always so with one seed).
enum class Decide { kPoint, kInterval };

/// Every claim (docs/benchmark.md lists them with their exact tests).
std::vector<Finding> CheckFindings(const NumbersOf& numbers, Decide decide);

/// A paired comparison of two rows run on the same setting: the differences a - b over the seeds
/// both ran (mIoU and IoU), each with its t-interval and the paired t-test.
struct Comparison {
    std::string setting, a, b;  ///< the training variant; the rows' labels
    std::vector<std::uint64_t> seeds;
    PairedTest miou, iou;
    /// From the mIoU difference: "<a> better" or "<b> better" when its interval excludes zero,
    /// else "not resolved at S seeds".
    std::string finding;
};

/// `a` against `b` on their shared seeds.
Comparison Compare(const std::string& setting, const std::string& a_label, const RowNumbers& a,
                   const std::string& b_label, const RowNumbers& b);

/// The report's comparisons on Tables I-III: at every setting, each method against the base
/// method (Table I's row of that variant, where there is one) and DPR-Occ against each baseline.
std::vector<Comparison> PairedComparisons(const NumbersOf& ours);

/// The paper's numbers as RowNumbers (classes moved from the paper's order to train ids).
std::map<std::string, std::map<std::string, RowNumbers>> PaperNumbers(const Reference& ref);

/// Writes REPORT/{report.md, report.html, report.tex, report.json, plots/*.png} from `results`,
/// all at once (built beside `out`, then renamed). Refuses an existing `out` unless `force` and
/// it is an earlier occnl-bench report.
void WriteReport(const fs::path& results, const fs::path& out, bool force);

}  // namespace occ::bench
