#pragma once

// Private to libocc (not installed): the one JSON form of a GridSpec that every manifest records
// (voxelize.json, refine.json, pack manifests, scores.json).
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "occ/core/Error.hpp"
#include "occ/core/GridSpec.hpp"

namespace occ::detail {

inline nlohmann::json GridToJson(const GridSpec& grid) {
    return {{"origin", {grid.origin.x(), grid.origin.y(), grid.origin.z()}},
            {"voxel_size", grid.voxel_size},
            {"dims", grid.dims}};
}

/// Parses GridToJson's form; throws occ::Error naming `source` when it is malformed.
inline GridSpec GridFromJson(const nlohmann::json& j, const std::string& source) {
    GridSpec grid;
    try {
        const auto origin = j.at("origin").get<std::vector<float>>();
        if (origin.size() != 3) Fail(source, ": grid.origin needs 3 values");
        grid.origin = {origin[0], origin[1], origin[2]};
        grid.voxel_size = j.at("voxel_size").get<float>();
        grid.dims = j.at("dims").get<std::array<int, 3>>();
    } catch (const nlohmann::json::exception& e) {
        Fail(source, ": bad grid (", e.what(), ")");
    }
    try {
        grid.Validate();
    } catch (const Error& e) {
        Fail(source, ": ", e.what());
    }
    return grid;
}

}  // namespace occ::detail
