#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "occ/core/GridSpec.hpp"

namespace occ {

class ClassTable;

/// One SSC voxel frame as in SemanticKITTI's `voxels/`: every array has grid.NumVoxels() entries in
/// file order (see GridSpec::Linear). Bit masks are unpacked to one byte (0/1) per voxel.
struct VoxelFrame {
    std::vector<std::uint8_t> input;     ///< `.bin`: occupancy of the current scan alone
    std::vector<std::uint16_t> labels;   ///< `.label`: RAW semantic ids (0, 10, ..., 252..259)
    std::vector<std::uint8_t> invalid;   ///< `.invalid`
    std::vector<std::uint8_t> occluded;  ///< `.occluded`
};

}  // namespace occ

namespace occ::io {

namespace fs = std::filesystem;

/// Reads a packed 1-bit-per-voxel file (`.bin`, `.invalid`, `.occluded`); its size must be exactly
/// grid.PackedBytes(). Returns one byte (0/1) per voxel.
std::vector<std::uint8_t> ReadVoxelBits(const fs::path& path, const GridSpec& grid);
/// Packs (voxel 0 = most significant bit of byte 0) and writes atomically.
void WriteVoxelBits(const fs::path& path, const std::vector<std::uint8_t>& bits,
                    const GridSpec& grid);

/// Reads a voxel `.label` (uint16 raw id per voxel); its size must be 2 * grid.NumVoxels().
/// With `classes`, every value must be a known raw id (throws naming the voxel and value).
std::vector<std::uint16_t> ReadVoxelLabels(const fs::path& path, const GridSpec& grid,
                                           const ClassTable* classes = nullptr);
/// Throws occ::Error naming the file, voxel and value when a label is not a known raw id.
void CheckVoxelLabels(const std::vector<std::uint16_t>& labels, const ClassTable& classes,
                      const fs::path& path, const GridSpec& grid);
void WriteVoxelLabels(const fs::path& path, const std::vector<std::uint16_t>& labels,
                      const GridSpec& grid);

/// The grid of a directory of voxel frames: the one recorded in its `voxelize.json` (written by
/// `occnl voxelize`), `refine.json` (`occnl refine`), `noise.json` (`occnl noise`) or
/// `export.json` (`occnl pack export`), else SemanticKITTI's 256 x 256 x 32. Throws
/// occ::Error naming the manifest when it is malformed.
GridSpec GridOfVoxelDir(const fs::path& dir);

/// What the record of an OccNL voxel directory says about its content.
struct VoxelDirRecord {
    fs::path file;            // DIR/voxelize.json, ...
    std::string sequence_id;  // KittiSequence::Identity() of the scans it came from ("" if unknown)
    std::vector<int> frames;  // the frames it lists
    bool lists_frames = false;
};
/// The record in `dir`, or nullopt for a directory no OccNL command wrote (the dataset's voxels/).
std::optional<VoxelDirRecord> ReadVoxelDirRecord(const fs::path& dir);

/// A directory of voxel frames: its grid (GridOfVoxelDir) and frame numbers (the NNNNNN.label
/// files).
struct VoxelDir {
    GridSpec grid;
    std::vector<int> frames;
};
/// Throws occ::Error when `dir` is not a directory, holds no frame, is the staging directory of
/// an interrupted command, or is an OccNL output whose frames are not those its record lists
/// (with each frame's four files).
VoxelDir ListVoxelDir(const fs::path& dir);

/// Reads DIR/NAME.{bin,label,invalid,occluded}; files listed in `skip` (e.g. "occluded") stay
/// empty.
VoxelFrame ReadVoxelFrame(const fs::path& dir, const std::string& name, const GridSpec& grid,
                          const std::vector<std::string>& skip = {});
/// Writes the four files of a frame (each atomically).
void WriteVoxelFrame(const fs::path& dir, const std::string& name, const VoxelFrame& frame,
                     const GridSpec& grid);

class KittiSequence;
/// Throws occ::Error when the voxels were not made from `seq`: their record names another
/// sequence (KittiSequence::Identity), or they are another sequence directory's voxels/.
void CheckVoxelsOfSequence(const fs::path& voxel_dir, const KittiSequence& seq);

}  // namespace occ::io
