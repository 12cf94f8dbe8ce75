#pragma once

// `occnl-bench report`: the paper's tables filled with a results directory's numbers, beside the
// paper's own, as Markdown, HTML and LaTeX; plots; and findings that check each qualitative claim
// of the paper on these numbers (docs/benchmark.md "Reports").
#include <array>
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "Runs.hpp"
#include "Spec.hpp"

namespace occ::bench {

namespace fs = std::filesystem;

/// One number set per (table, row): ours or the paper's, percent; classes by train id 1..19
/// (index 0 unused), NaN where not printed.
struct RowNumbers {
    double iou = 0.0, miou = 0.0;
    std::array<double, 20> classes{};
    bool has_classes = false;
};

/// Looks up a row's numbers; nullptr when the row has none.
using NumbersOf =
    std::function<const RowNumbers*(const std::string& table, const std::string& row)>;

/// A qualitative claim of the paper checked on a set of numbers.
struct Finding {
    std::string claim;     ///< the paper's claim, in its words
    std::string verdict;   ///< holds | does not hold | not run
    std::string evidence;  ///< the numbers it was decided on
};

/// Every claim (docs/benchmark.md lists them with their exact tests).
std::vector<Finding> CheckFindings(const NumbersOf& numbers);

/// The paper's numbers as RowNumbers (classes moved from the paper's order to train ids).
std::map<std::string, std::map<std::string, RowNumbers>> PaperNumbers(const Reference& ref);

/// Writes REPORT/{report.md, report.html, report.tex, report.json, plots/*.png} from `results`,
/// all at once (built beside `out`, then renamed). Refuses an existing `out` unless `force` and
/// it is an earlier occnl-bench report.
void WriteReport(const fs::path& results, const fs::path& out, bool force);

}  // namespace occ::bench
