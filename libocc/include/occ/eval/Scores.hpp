#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "occ/eval/Confusion.hpp"

namespace occ::eval {

/// One category's counts and IoU (official iouEval.getStats / getIoU).
struct ClassScore {
    std::uint64_t tp = 0;
    std::uint64_t fp = 0;  ///< predicted as this category, ground truth another
    std::uint64_t fn = 0;  ///< ground truth this category, predicted another
    double iou = 0.0;      ///< tp / (tp + fp + fn + 1e-15)
};

/// The official SSC scores (semantic-kitti-api evaluate_completion.py), computed in the same
/// floating-point operations so that every digit agrees.
struct SscScores {
    std::array<ClassScore, kNumClasses> classes;  ///< index = train id; 0 = empty
    double iou_mean = 0.0;        ///< mean IoU of classes 1..19 (absent classes count 0)
    double iou_completion = 0.0;  ///< sum(conf[1:,1:]) / (sum(conf) - conf[0][0]); NaN if 0/0
    double precision = 0.0;       ///< sum(conf[1:,1:]) / (sum(conf[1:,:]) + float32 eps)
    double recall = 0.0;          ///< sum(conf[1:,1:]) / (sum(conf[:,1:]) + float32 eps)
    std::uint64_t evaluated = 0;  ///< voxels in the matrix
};

SscScores Score(const ConfusionMatrix& conf);

/// numpy's mean of float64 values (pairwise summation in blocks of 8, as numpy 1.x's
/// pairwise_sum for fewer than 128 values, then one division), so the mean matches to the bit.
double NumpyMean(const double* values, std::size_t n);

/// Python's repr() of a float (shortest round-trip digits; exponent form below 1e-4 and from 1e16)
/// as PyYAML writes it: ".nan", ".inf", and "1.0e-05" rather than "1e-05".
std::string YamlFloat(double value);

/// `scores.txt` exactly as evaluate_completion.py writes it (yaml.dump, keys sorted): iou_<class>
/// for classes 1..19 named by `classes` (labels[learning_map_inv[c]]), iou_completion, iou_mean.
std::string OfficialScoresTxt(const SscScores& scores, const ClassTable& classes);

/// The official name of train class c: the raw label name of learning_map_inv[c].
std::string OfficialClassName(const ClassTable& classes, int c);

}  // namespace occ::eval
