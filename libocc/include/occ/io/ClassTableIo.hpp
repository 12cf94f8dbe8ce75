#pragma once

#include <cstdint>
#include <filesystem>
#include <map>

#include "occ/core/ClassTable.hpp"

namespace occ::io {

/// Loads a class table from a semantic-kitti.yaml (the official semantic-kitti-api file or OccNL's
/// own, which adds the optional keys `moving` and `train_names`). Colours in `color_map` are BGR.
/// Throws occ::Error naming the file and key on missing or ill-typed entries.
ClassTable LoadClassTable(const std::filesystem::path& path);

/// The file's `content` table: each raw id's share of all points of SemanticKITTI (the official
/// file's statistics over the whole dataset). Empty if the file has none.
std::map<std::uint16_t, double> LoadContentShares(const std::filesystem::path& path);
/// The shipped table's content shares, loaded once; thread-safe.
const std::map<std::uint16_t, double>& DefaultContentShares();

/// OccNL's shipped table (libocc/data/semantic-kitti.yaml), loaded once and cached; thread-safe.
const ClassTable& DefaultClassTable();

}  // namespace occ::io
