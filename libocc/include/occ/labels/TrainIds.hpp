#pragma once

#include <cstdint>
#include <vector>

#include "occ/core/ClassTable.hpp"

namespace occ::labels {

/// The train ids of a voxel frame's raw labels (shared/spec/protocol.md): each raw id through the
/// evaluation LUT (ClassTable::EvalId), and ClassTable::kIgnore (255) where `invalid` is set.
/// `raw` and `invalid` have one entry per voxel.
std::vector<std::uint8_t> TrainIds(const std::vector<std::uint16_t>& raw,
                                   const std::vector<std::uint8_t>& invalid,
                                   const ClassTable& classes);

}  // namespace occ::labels
