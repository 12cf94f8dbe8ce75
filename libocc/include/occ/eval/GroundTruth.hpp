#pragma once

#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "occ/core/ClassTable.hpp"
#include "occ/core/GridSpec.hpp"

namespace occ::eval {

namespace fs = std::filesystem;

/// One evaluated frame: a sequence ("08") and a frame number (the scan index, 0, 5, ...).
struct FrameKey {
    std::string sequence;
    int frame = 0;
    bool operator<(const FrameKey& o) const {
        return sequence != o.sequence ? sequence < o.sequence : frame < o.frame;
    }
    bool operator==(const FrameKey& o) const { return sequence == o.sequence && frame == o.frame; }
};

/// Frame files are read in pieces of this many bytes (a multiple of 16: 8 uint16 voxels and their
/// byte of .invalid bits), so that scoring a frame touches little fresh memory.
inline constexpr std::size_t kEvalChunkBytes = std::size_t{256} << 10;

/// Scratch memory of one thread while loading frames (reused from frame to frame).
struct FrameBuffers {
    std::vector<std::uint8_t> labels;   ///< raw bytes of a .label file (or a piece of it)
    std::vector<std::uint8_t> invalid;  ///< packed .invalid bits
    std::vector<std::uint8_t> pred;     ///< raw bytes of a prediction (or a piece of it)
    std::vector<std::uint8_t> target;   ///< the evaluation target (see MakeTarget)
    std::vector<std::uint8_t> piece;    ///< one piece of it (StreamTarget)
};

/// A piece of a frame's target: `count` voxels from voxel `first`.
using TargetPiece =
    std::function<void(const std::uint8_t* target, std::size_t first, std::size_t count)>;

/// Where the evaluation targets come from: SemanticKITTI's voxels/, a directory of refined labels
/// in the same format, or an OccNL pack. Implementations are thread-safe for LoadTarget.
class GroundTruth {
  public:
    virtual ~GroundTruth() = default;
    virtual const GridSpec& Grid() const = 0;
    /// The frames to evaluate, sorted by sequence then frame.
    virtual const std::vector<FrameKey>& Frames() const = 0;
    /// Fills buffers.target with the frame's target (Grid().NumVoxels() bytes: train id or 255 for
    /// voxels not evaluated). Throws occ::Error naming the file for broken ground truth.
    virtual void LoadTarget(const FrameKey& key, FrameBuffers& buffers) const = 0;
    /// The same target in pieces, in voxel order (`count` a multiple of 8 but for the last
    /// piece). The default loads it whole and hands it over as one piece; voxel directories read
    /// their files piece by piece, so that scoring touches no whole-frame buffer.
    virtual void StreamTarget(const FrameKey& key, FrameBuffers& buffers,
                              const TargetPiece& piece) const;
    /// For reports: "SemanticKITTI voxels under /data/kitti".
    virtual std::string Describe() const = 0;
    /// The ground-truth frames of another sequence of the same dataset, when known (used to say
    /// that a submission's sequences look mixed up); empty otherwise.
    virtual std::vector<int> FramesOfSequence(const std::string& sequence) const;
};

/// SemanticKITTI's own `voxels/` of `sequences` under `dataset_root` (ROOT/sequences/XX/voxels):
/// NNNNNN.label raw uint16 ids + NNNNNN.invalid packed bits; the frame set is the .label files, as
/// evaluate_completion.py lists them. The grid comes from io::GridOfVoxelDir and must agree across
/// sequences.
std::unique_ptr<GroundTruth> OpenDatasetVoxels(const fs::path& dataset_root,
                                               const std::vector<std::string>& sequences,
                                               const ClassTable& classes);

/// A labels directory given by the user (e.g. `occnl refine` output): for each sequence XX,
/// DIR/sequences/XX/voxels, DIR/XX, or DIR itself when one sequence is evaluated and DIR holds
/// .label files. Throws occ::Error saying which layouts were tried when none fits.
std::unique_ptr<GroundTruth> OpenLabelsDir(const fs::path& dir,
                                           const std::vector<std::string>& sequences,
                                           const fs::path& dataset_root, const ClassTable& classes);

}  // namespace occ::eval
