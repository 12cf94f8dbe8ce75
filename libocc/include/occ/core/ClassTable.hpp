#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace occ {

/// RGB colour, 0..255 per channel.
using Rgb = std::array<std::uint8_t, 3>;

/// One raw SemanticKITTI class (a 16-bit semantic id as stored in point and voxel labels).
struct RawClass {
    std::uint16_t raw = 0;   ///< raw semantic id (0, 1, 10, ..., 252..259)
    std::string name;        ///< e.g. "moving-car"
    Rgb rgb{0, 0, 0};        ///< display colour
    std::uint8_t train = 0;  ///< learning_map: train id 0..kNumTrain-1
    bool moving = false;     ///< a dynamic (moving) class, 252-259 in SemanticKITTI
};

/// What a class table is built from (parsed at the edge, see occ/io/ClassTableIo.hpp).
struct ClassTableData {
    std::vector<RawClass> raw_classes;        ///< every known raw id
    std::vector<std::uint16_t> train_to_raw;  ///< learning_map_inv, one entry per train id
    std::vector<bool> train_ignored;          ///< learning_ignore, one entry per train id
    std::vector<std::string> train_names;     ///< optional; default: raw names, train 0 = "empty"
};

/// The class table: raw ids <-> train ids, names, colours, moving ids and the evaluation LUT.
/// Immutable once built; thread-safe to share.
class ClassTable {
  public:
    static constexpr int kNumTrain = 20;          ///< empty + 19 semantic classes
    static constexpr std::uint8_t kIgnore = 255;  ///< train-id space only: ignore / invalid

    /// Validates and indexes `data`; throws occ::Error (naming `source`) on inconsistencies.
    ClassTable(ClassTableData data, std::string source);

    /// Whether `raw` is listed in the table.
    bool IsKnown(std::uint16_t raw) const { return known_[raw] != 0; }
    /// learning_map; unknown raw ids map to 0 (as semantic-kitti-api's LUT with default 0).
    std::uint8_t TrainId(std::uint16_t raw) const { return train_lut_[raw]; }
    /// The completion-evaluation LUT: raw 0 -> 0; raw ids learning_map sends to 0 (1, 52, 99) and
    /// unknown ids -> kIgnore; all others -> their train id.
    std::uint8_t EvalId(std::uint16_t raw) const { return eval_lut_[raw]; }
    const std::array<std::uint8_t, 65536>& EvalLut() const { return eval_lut_; }
    /// Raw ids 252-259 in SemanticKITTI.
    bool IsMoving(std::uint16_t raw) const { return moving_[raw] != 0; }
    /// learning_map_inv.
    std::uint16_t RawOfTrain(int train) const;
    const std::string& TrainName(int train) const;
    Rgb TrainRgb(int train) const;
    /// The raw class entry; throws occ::Error for unknown ids.
    const RawClass& Raw(std::uint16_t raw) const;
    const std::vector<RawClass>& RawClasses() const { return data_.raw_classes; }
    /// Where the table came from (a file path or "built-in").
    const std::string& Source() const { return source_; }

  private:
    ClassTableData data_;
    std::string source_;
    std::array<std::uint8_t, 65536> known_{};
    std::array<std::uint8_t, 65536> moving_{};
    std::array<std::uint8_t, 65536> train_lut_{};
    std::array<std::uint8_t, 65536> eval_lut_{};
    std::array<int, 65536> index_{};  // raw id -> position in data_.raw_classes
};

}  // namespace occ
