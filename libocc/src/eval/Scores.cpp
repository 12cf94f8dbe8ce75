#include "occ/eval/Scores.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>
#include <utility>
#include <vector>

#include "occ/core/Error.hpp"

namespace occ::eval {

SscScores Score(const ConfusionMatrix& conf) {
    SscScores s;
    std::uint64_t row[kNumClasses] = {};
    std::uint64_t col[kNumClasses] = {};
    std::uint64_t total = 0;
    std::uint64_t occupied_both = 0;  // sum(conf[1:,1:])
    for (int p = 0; p < kNumClasses; ++p) {
        for (int g = 0; g < kNumClasses; ++g) {
            const std::uint64_t c = conf.At(p, g);
            row[p] += c;
            col[g] += c;
            total += c;
            if (p > 0 && g > 0) occupied_both += c;
        }
    }
    for (int c = 0; c < kNumClasses; ++c) {
        ClassScore& cs = s.classes[static_cast<std::size_t>(c)];
        cs.tp = conf.At(c, c);
        cs.fp = row[c] - cs.tp;
        cs.fn = col[c] - cs.tp;
        // numpy: int64 tp / (int64 (tp + fp + fn) + 1e-15), all in float64.
        cs.iou = static_cast<double>(cs.tp) / (static_cast<double>(cs.tp + cs.fp + cs.fn) + 1e-15);
    }
    double ious[kNumClasses - 1];
    for (int c = 1; c < kNumClasses; ++c) ious[c - 1] = s.classes[static_cast<std::size_t>(c)].iou;
    s.iou_mean = NumpyMean(ious, kNumClasses - 1);
    // evaluate_completion.py: epsilon = np.finfo(np.float32).eps on precision and recall only.
    const double eps = static_cast<double>(std::numeric_limits<float>::epsilon());
    std::uint64_t pred_occ = 0;  // sum(conf[1:,:])
    std::uint64_t gt_occ = 0;    // sum(conf[:,1:])
    for (int c = 1; c < kNumClasses; ++c) {
        pred_occ += row[c];
        gt_occ += col[c];
    }
    const double both = static_cast<double>(occupied_both);
    s.precision = both / (static_cast<double>(pred_occ) + eps);
    s.recall = both / (static_cast<double>(gt_occ) + eps);
    const std::uint64_t non_empty = total - conf.At(0, 0);
    s.iou_completion = non_empty == 0 ? std::numeric_limits<double>::quiet_NaN()
                                      : both / static_cast<double>(non_empty);
    s.evaluated = total;
    return s;
}

double NumpyMean(const double* values, std::size_t n) {
    if (n == 0) return std::numeric_limits<double>::quiet_NaN();
    if (n > 128) Fail("NumpyMean: only the unblocked form (n <= 128) is implemented");
    double sum = 0.0;
    if (n < 8) {
        for (std::size_t i = 0; i < n; ++i) sum += values[i];
    } else {
        double r[8];
        for (std::size_t j = 0; j < 8; ++j) r[j] = values[j];
        std::size_t i = 8;
        for (; i < n - n % 8; i += 8) {
            for (std::size_t j = 0; j < 8; ++j) r[j] += values[i + j];
        }
        sum = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
        for (; i < n; ++i) sum += values[i];
    }
    return sum / static_cast<double>(n);
}

std::string YamlFloat(double value) {
    if (std::isnan(value)) return ".nan";
    if (std::isinf(value)) return value > 0 ? ".inf" : "-.inf";
    if (value == 0.0) return std::signbit(value) ? "-0.0" : "0.0";
    char buf[64];
    const auto res = std::to_chars(buf, buf + sizeof buf, value, std::chars_format::scientific);
    const std::string sci(buf, res.ptr);  // "-1.2345e-05": shortest round-trip digits
    const std::size_t e = sci.find('e');
    std::string mantissa = sci.substr(0, e);
    const int exponent = std::stoi(sci.substr(e + 1));
    std::string sign;
    if (mantissa[0] == '-') {
        sign = "-";
        mantissa.erase(0, 1);
    }
    std::string digits;
    for (const char c : mantissa) {
        if (c != '.') digits += c;
    }
    const int decpt = exponent + 1;  // value = 0.DIGITS * 10^decpt
    const auto nd = static_cast<int>(digits.size());
    std::string out;
    if (decpt <= -4 || decpt > 16) {
        // Python repr's exponent form, then PyYAML's ".0" before the exponent when there is no dot.
        out = digits.substr(0, 1) + "." + (nd > 1 ? digits.substr(1) : std::string("0"));
        char exp[16];
        std::snprintf(exp, sizeof exp, "e%c%02d", exponent < 0 ? '-' : '+', std::abs(exponent));
        out += exp;
    } else if (decpt <= 0) {
        out = "0." + std::string(static_cast<std::size_t>(-decpt), '0') + digits;
    } else if (decpt >= nd) {
        out = digits + std::string(static_cast<std::size_t>(decpt - nd), '0') + ".0";
    } else {
        out = digits.substr(0, static_cast<std::size_t>(decpt)) + "." +
              digits.substr(static_cast<std::size_t>(decpt));
    }
    return sign + out;
}

std::string OfficialClassName(const ClassTable& classes, int c) {
    return classes.Raw(classes.RawOfTrain(c)).name;
}

std::string OfficialScoresTxt(const SscScores& scores, const ClassTable& classes) {
    std::vector<std::pair<std::string, double>> entries = {
        {"iou_completion", scores.iou_completion}, {"iou_mean", scores.iou_mean}};
    for (int c = 1; c < kNumClasses; ++c) {
        entries.emplace_back("iou_" + OfficialClassName(classes, c),
                             scores.classes[static_cast<std::size_t>(c)].iou);
    }
    std::sort(entries.begin(), entries.end());  // yaml.dump sorts keys
    std::string out;
    for (const auto& [key, value] : entries) out += key + ": " + YamlFloat(value) + "\n";
    return out;
}

}  // namespace occ::eval
