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
        const fs::path dir = dirs_.at(key.sequence);
        const std::string name = io::FrameName(key.frame);
        const auto n = static_cast<std::size_t>(grid_.NumVoxels());
        const fs::path label_path = dir / (name + ".label");
        io::ReadExactInto(dir / (name + ".invalid"), grid_.PackedBytes(), "1 bit per voxel",
                          b.invalid);
        b.target.resize(n);
        // The labels in pieces of kEvalChunkBytes (a multiple of 16 bytes: 8 voxels, one byte of
        // .invalid bits), each mapped straight into the target.
        TargetCheck check;
        io::ReadExactInChunks(
            label_path, 2 * n, "uint16 raw id per voxel", kEvalChunkBytes, b.labels,
            [&](const std::uint8_t* data, std::size_t offset, std::size_t size) {
                const std::size_t first = offset / 2;
                const TargetCheck c = MakeTarget(reinterpret_cast<const std::uint16_t*>(data),
                                                 b.invalid.data() + first / 8, size / 2, lut_,
                                                 b.target.data() + first);
                if (c.unknown_voxel >= 0 && check.unknown_voxel < 0) {
                    check = c;
                    check.unknown_voxel += static_cast<std::int64_t>(first);
                }
            });
        if (check.unknown_voxel >= 0) {
            const VoxelIndex v = grid_.Unravel(check.unknown_voxel);
            Fail(io::ShortPath(label_path), ": voxel ", check.unknown_voxel, " (", v[0], ",", v[1],
                 ",", v[2], ") has unknown raw id ", check.unknown_value);
        }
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
