#pragma once

#include <filesystem>
#include <utility>
#include <vector>

#include "occ/core/ClassTable.hpp"
#include "occ/core/GridSpec.hpp"
#include "occ/eval/Confusion.hpp"

namespace occ::eval::reference {

/// A plain transcription of evaluate_completion.py for (ground-truth .label, prediction .label)
/// pairs: whole arrays remapped through the LUT, masked by LUT(gt) != 255 and invalid == 0, one
/// increment per voxel. Single-threaded, no shortcuts: the oracle of the tests and the baseline of
/// the benchmark. Throws occ::Error where the official script would crash (a prediction value
/// that is not a class at an evaluated voxel).
ConfusionMatrix EvaluatePairs(
    const std::vector<std::pair<std::filesystem::path, std::filesystem::path>>& pairs,
    const GridSpec& grid, const ClassTable& classes);

}  // namespace occ::eval::reference
