#include "occ/eval/GroundTruth.hpp"

#include <algorithm>
#include <cctype>

#include "occ/core/Error.hpp"
#include "occ/eval/Confusion.hpp"
#include "occ/io/Files.hpp"
#include "occ/io/KittiSequence.hpp"
#include "occ/io/VoxelIo.hpp"

namespace occ::eval {

std::vector<int> GroundTruth::FramesOfSequence(const std::string&) const { return {}; }

void GroundTruth::StreamTarget(const FrameKey& key, FrameBuffers& buffers,
                               const TargetPiece& piece) const {
    LoadTarget(key, buffers);
    piece(buffers.target.data(), 0, buffers.target.size());
}

namespace {

bool HasLabelFiles(const fs::path& dir) {
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) return false;
    for (const fs::directory_entry& e : fs::directory_iterator(dir, ec)) {
        if (e.path().extension() == ".label") return true;
    }
    return false;
}

class VoxelDirs final : public GroundTruth {
  public:
    VoxelDirs(const std::map<std::string, fs::path>& dirs, const ClassTable& classes,
              std::string describe, fs::path dataset_root)
        : dirs_(dirs),
          lut_(classes),
          describe_(std::move(describe)),
          dataset_root_(std::move(dataset_root)) {
        if (dirs_.empty()) Fail("evaluation: no sequence to evaluate");
        bool first = true;
        for (const auto& [seq, dir] : dirs_) {
            std::error_code ec;
            if (!fs::is_directory(dir, ec)) Fail(dir.string(), ": no such directory");
            const GridSpec grid = io::GridOfVoxelDir(dir);
            if (first) {
                grid_ = grid;
                first = false;
            } else if (grid != grid_) {
                Fail(dir.string(), ": grid ", grid.Describe(), " differs from ", grid_.Describe(),
                     " of the other sequences");
            }
            const std::vector<int> frames = io::ListFrames(dir, ".label");
            if (frames.empty()) Fail(dir.string(), ": no NNNNNN.label ground-truth files");
            for (const int f : frames) frames_.push_back({seq, f});
        }
        std::sort(frames_.begin(), frames_.end());
    }

    const GridSpec& Grid() const override { return grid_; }
    const std::vector<FrameKey>& Frames() const override { return frames_; }
    std::string Describe() const override { return describe_; }

    void LoadTarget(const FrameKey& key, FrameBuffers& b) const override {
        b.target.resize(static_cast<std::size_t>(grid_.NumVoxels()));
        StreamTarget(key, b, [&](const std::uint8_t* t, std::size_t first, std::size_t count) {
            std::copy(t, t + count, b.target.begin() + static_cast<std::ptrdiff_t>(first));
        });
    }

    void StreamTarget(const FrameKey& key, FrameBuffers& b,
                      const TargetPiece& piece) const override {
        const fs::path dir = dirs_.at(key.sequence);
        const std::string name = io::FrameName(key.frame);
        const auto n = static_cast<std::size_t>(grid_.NumVoxels());
        const fs::path label_path = dir / (name + ".label");
        io::ReadExactInto(dir / (name + ".invalid"), grid_.PackedBytes(), "1 bit per voxel",
                          b.invalid);
        // The labels in pieces of kEvalChunkBytes (a multiple of 16 bytes: 8 voxels, one byte of
        // .invalid bits), each mapped into a piece of the target and handed on.
        io::ReadExactInChunks(
            label_path, 2 * n, "uint16 raw id per voxel", kEvalChunkBytes, b.labels,
            [&](const std::uint8_t* data, std::size_t offset, std::size_t size) {
                const std::size_t first = offset / 2;
                const std::size_t count = size / 2;
                b.piece.resize(count);
                const TargetCheck c =
                    MakeTarget(reinterpret_cast<const std::uint16_t*>(data),
                               b.invalid.data() + first / 8, count, lut_, b.piece.data());
                if (c.unknown_voxel >= 0) {  // the first in the frame: pieces come in order
                    const std::int64_t at = c.unknown_voxel + static_cast<std::int64_t>(first);
                    const VoxelIndex v = grid_.Unravel(at);
                    Fail(io::ShortPath(label_path), ": voxel ", at, " (", v[0], ",", v[1], ",",
                         v[2], ") has unknown raw id ", c.unknown_value);
                }
                piece(b.piece.data(), first, count);
            });
    }

    std::vector<int> FramesOfSequence(const std::string& sequence) const override {
        if (dataset_root_.empty()) return {};
        const fs::path dir = dataset_root_ / "sequences" / sequence / "voxels";
        if (!HasLabelFiles(dir)) return {};
        try {
            return io::ListFrames(dir, ".label");
        } catch (const Error&) {
            return {};
        }
    }

  private:
    std::map<std::string, fs::path> dirs_;
    EvalLut lut_;
    std::string describe_;
    fs::path dataset_root_;
    GridSpec grid_;
    std::vector<FrameKey> frames_;
};

}  // namespace

std::unique_ptr<GroundTruth> OpenDatasetVoxels(const fs::path& dataset_root,
                                               const std::vector<std::string>& sequences,
                                               const ClassTable& classes) {
    std::map<std::string, fs::path> dirs;
    for (const std::string& s : sequences) {
        const std::string seq = io::NormalizeSequence(s);
        const fs::path dir = dataset_root / "sequences" / seq / "voxels";
        std::error_code ec;
        if (!fs::is_directory(dir, ec)) {
            Fail(dir.string(), ": no such directory (the dataset has no voxel labels for sequence ",
                 seq, "; SemanticKITTI releases them for sequences 00-10)");
        }
        dirs[seq] = dir;
    }
    return std::make_unique<VoxelDirs>(
        dirs, classes, "SemanticKITTI voxels under " + dataset_root.string(), dataset_root);
}

std::unique_ptr<GroundTruth> OpenLabelsDir(const fs::path& dir,
                                           const std::vector<std::string>& sequences,
                                           const fs::path& dataset_root,
                                           const ClassTable& classes) {
    std::map<std::string, fs::path> dirs;
    for (const std::string& s : sequences) {
        const std::string seq = io::NormalizeSequence(s);
        const fs::path candidates[] = {dir / "sequences" / seq / "voxels", dir / seq};
        fs::path found;
        for (const fs::path& c : candidates) {
            if (HasLabelFiles(c)) {
                found = c;
                break;
            }
        }
        if (found.empty() && sequences.size() == 1 && HasLabelFiles(dir)) found = dir;
        if (found.empty()) {
            Fail(dir.string(), ": no labels for sequence ", seq, " (looked for ",
                 candidates[0].string(), "/*.label, ", candidates[1].string(), "/*.label",
                 sequences.size() == 1 ? " and " + dir.string() + "/*.label" : std::string(), ")");
        }
        dirs[seq] = found;
    }
    return std::make_unique<VoxelDirs>(dirs, classes, "labels in " + dir.string(), dataset_root);
}

}  // namespace occ::eval
