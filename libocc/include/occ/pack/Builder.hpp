#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "occ/core/ClassTable.hpp"
#include "occ/pack/Recipe.hpp"

namespace occ::pack {

struct BuildOptions {
    std::vector<std::string> variants;   ///< empty = every variant of the recipe
    std::vector<std::string> sequences;  ///< empty = every sequence of the recipe
    int shard_index = 0;  ///< this build makes the frames with index % count == index
    int shard_count = 1;
    int threads = 0;     ///< 0 = all cores; the bytes do not depend on it
    bool force = false;  ///< replace a build of another recipe, source or class table in OUT
    /// Check the inputs, hash the sources (cached in OUT) and claim OUT (build.json), then stop:
    /// the first job of a sharded build, so that its shards find the hashes cached.
    bool prepare_only = false;
    /// Build from voxels/ folders that are the pre-2020-08 release shifted up one voxel
    /// (fusion::CheckVoxelRelease); refused otherwise.
    bool allow_shifted_voxels = false;
    /// Called (one thread at a time) after each frame: done, total, and what is being built.
    std::function<void(int done, int total, const std::string& what)> on_progress;
};

struct BuildSummary {
    std::string pack_id;    ///< empty until the manifest is written
    int units = 0;          ///< frames (sequence, frame) this build was responsible for
    int built = 0;          ///< frame files written
    int reused = 0;         ///< frame files found complete from an earlier (killed) run, verified
    bool complete = false;  ///< every frame of every variant exists and the manifest is written
    double fingerprint_seconds = 0.0;
    double seconds = 0.0;
};

/// Builds the variants of `recipe` from the SemanticKITTI tree at `kitti_root` into `out_dir`,
/// straight through the library: refinement of the dataset's voxels/, noise, trailing fusion,
/// compression. Each frame file is written atomically; a build that is killed and run again reuses
/// (after verifying) the files already there, so the result is byte-identical to an uninterrupted
/// build, whatever the threads or shards. The manifest is written once every frame exists (by the
/// last shard, or by a final run without a shard). Throws occ::Error for bad input, and when
/// `out_dir` holds a build of another recipe or source.
BuildSummary BuildPack(const std::filesystem::path& kitti_root,
                       const std::filesystem::path& out_dir, const Recipe& recipe,
                       const ClassTable& classes, const BuildOptions& options = {});

/// "I/N" -> (I, N); throws occ::Error unless 0 <= I < N.
std::pair<int, int> ParseShard(const std::string& text);

/// The SHA-256 fingerprint of the inputs a build reads, over sorted lines "PATH SIZE SHA256"
/// (paths relative to the dataset root): calib.txt, poses.txt, times.txt, velodyne/, labels/ and
/// the voxels/ .label and .invalid files of each sequence. Per-file hashes are cached in
/// `cache_file` (by size and modification time) so a resumed build does not hash again; the
/// updated cache is returned in `cache_text` for the caller to write where the build goes.
struct SourceFingerprint {
    std::string sha256;
    std::uint64_t files = 0;
    std::uint64_t bytes = 0;
    std::string cache_text;
};
SourceFingerprint FingerprintSources(const std::filesystem::path& kitti_root,
                                     const std::vector<std::string>& sequences,
                                     const std::filesystem::path& cache_file, int threads);

}  // namespace occ::pack
