#pragma once

#include <filesystem>

#include "occ/core/ClassTable.hpp"

namespace occ::io {

/// Loads a class table from a semantic-kitti.yaml (the official semantic-kitti-api file or OccNL's
/// own, which adds the optional keys `moving` and `train_names`). Colours in `color_map` are BGR.
/// Throws occ::Error naming the file and key on missing or ill-typed entries.
ClassTable LoadClassTable(const std::filesystem::path& path);

/// OccNL's shipped table (libocc/data/semantic-kitti.yaml), loaded once and cached; thread-safe.
const ClassTable& DefaultClassTable();

}  // namespace occ::io
