#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "occ/core/ClassTable.hpp"

namespace occ::eval {

/// Categories of the SSC metric: 0 = empty, 1..19 = the semantic classes (train ids).
inline constexpr int kNumClasses = ClassTable::kNumTrain;

/// The official confusion matrix conf[pred][gt] over train ids, accumulated over every evaluated
/// voxel of every frame (semantic-kitti-api's iouEval). Integer counts, so merging is exact and the
/// result does not depend on frame order or threads.
class ConfusionMatrix {
  public:
    std::uint64_t At(int pred, int gt) const { return counts_[Cell(pred, gt)]; }
    void Add(int pred, int gt, std::uint64_t n = 1) { counts_[Cell(pred, gt)] += n; }
    void Merge(const ConfusionMatrix& other);
    /// Evaluated voxels.
    std::uint64_t Total() const;
    const std::array<std::uint64_t, kNumClasses * kNumClasses>& Counts() const { return counts_; }
    std::uint64_t* Data() { return counts_.data(); }
    bool operator==(const ConfusionMatrix& o) const { return counts_ == o.counts_; }
    bool operator!=(const ConfusionMatrix& o) const { return counts_ != o.counts_; }

  private:
    static std::size_t Cell(int pred, int gt) {
        return static_cast<std::size_t>(pred * kNumClasses + gt);
    }
    std::array<std::uint64_t, kNumClasses * kNumClasses> counts_{};
};

/// A frame's evaluation target: one byte per voxel, the ground truth's train id (0..19) where the
/// voxel is evaluated and ClassTable::kIgnore (255) where it is not.
inline constexpr std::uint8_t kNotEvaluated = ClassTable::kIgnore;

/// What MakeTarget found wrong: the first voxel whose raw id the class table does not know.
struct TargetCheck {
    std::int64_t unknown_voxel = -1;  ///< -1 when every raw id is known
    std::uint16_t unknown_value = 0;
};

/// The evaluation LUT of both sides, built once from a class table: raw id -> train id (0..19),
/// 255 for known ids that evaluation ignores (1 outlier, 52, 99), kUnknown for ids the table does
/// not know.
class EvalLut {
  public:
    static constexpr std::uint8_t kUnknown = 254;
    explicit EvalLut(const ClassTable& classes);
    std::uint8_t operator[](std::uint16_t raw) const { return lut_[raw]; }

  private:
    std::array<std::uint8_t, 65536> lut_{};
};

/// The official evaluation target from raw ground-truth labels and the packed `.invalid` bits
/// (numpy packbits order): evaluated iff EvalId(raw) != 255 and the invalid bit is 0. `target` gets
/// n bytes. Raw ids the table does not know are reported (and not evaluated).
TargetCheck MakeTarget(const std::uint16_t* raw, const std::uint8_t* invalid_packed, std::size_t n,
                       const EvalLut& lut, std::uint8_t* target);

/// Adds one frame of predictions in RAW ids (the submission format), mapped through the same
/// evaluation LUT as the ground truth, to `conf` at every evaluated voxel. Returns the number of
/// voxels on which evaluate_completion.py would crash: values that are not raw ids of the table
/// (anywhere: its LUT lookup fails) and ignored ids (1, 52, 99) where the voxel is evaluated (an
/// index outside the matrix). When it is > 0 the caller must treat the frame as broken (conf has
/// been updated with the other voxels only).
std::int64_t AccumulateRaw(const std::uint16_t* pred_raw, const std::uint8_t* target, std::size_t n,
                           const EvalLut& lut, ConfusionMatrix& conf);

/// The same for predictions already in train ids (0..19), as a network's argmax: for the trainer.
/// Returns the number of values > 19.
std::int64_t AccumulateTrain(const std::uint8_t* pred_train, const std::uint8_t* target,
                             std::size_t n, ConfusionMatrix& conf);

}  // namespace occ::eval
