#pragma once

// The output side every writing command shares: --force, and a staged output that appears all at
// once (occ::io::StagedOutput::Produce).
#include <CLI/CLI.hpp>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "occ/core/Error.hpp"
#include "occ/io/OutputDir.hpp"

namespace occ::cli {

inline void AddForce(CLI::App* cmd, bool& force, const std::string& record) {
    cmd->add_flag("--force", force,
                  "Replace OUT when it holds earlier output of this command (its " + record +
                      "); nothing else is ever replaced");
}

/// --allow-shifted-voxels: the commands that read a dataset's voxels/ refuse the pre-2020-08
/// release shifted up one voxel (fusion::CheckVoxelRelease) without it.
inline void AddAllowShifted(CLI::App* cmd, bool& allow) {
    cmd->add_flag("--allow-shifted-voxels", allow,
                  "Read voxels/ even when they are the pre-2020-08 SemanticKITTI release, shifted "
                  "up one voxel (semantic-kitti-api #49)");
}

/// Runs `write(dir)` into a staging directory for `out`, then commits it as `out`. On any error
/// the staging directory is removed, `out` is left as it was, and the message names `out`.
template <typename Write>
void WriteStaged(const std::filesystem::path& out, const io::OutputKind& kind,
                 const std::vector<std::filesystem::path>& inputs, bool force, Write&& write) {
    io::StagedOutput(out, kind, inputs, force).Produce(std::forward<Write>(write));
}

}  // namespace occ::cli
