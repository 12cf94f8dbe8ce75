#pragma once

// Training data: a torch::data dataset over the frames of a pack variant, with the input
// occupancy of each frame from the dataset (voxels/*.bin, or fused from the current scan when
// absent), coarsened to the training grid, and seeded x / y flips.
#include <torch/torch.h>

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "Downsample.hpp"
#include "occ/io/KittiSequence.hpp"
#include "occ/pack/Pack.hpp"

namespace occ::train {

struct FrameRef {
    std::string sequence;
    int frame = 0;
};

/// Loads (input, target) pairs of frames; thread-safe.
class FrameSource {
  public:
    FrameSource(std::shared_ptr<const pack::Pack> pack, std::string variant,
                const std::vector<std::string>& sequences, const std::filesystem::path& kitti_root,
                int downsample, int max_frames, LabelDownscale rule = LabelDownscale::kLmscnet);
    std::size_t Size() const { return frames_.size(); }
    const FrameRef& Frame(std::size_t i) const { return frames_.at(i); }
    const GridSpec& TrainGrid() const { return grid_; }
    int Downsample() const { return downsample_; }
    /// Input [Z, X, Y] float (height as channels) and target [X, Y, Z] int64, flipped along x
    /// and/or y.
    std::pair<torch::Tensor, torch::Tensor> Load(std::size_t i, bool flip_x = false,
                                                 bool flip_y = false) const;
    /// The frame's input occupancy at the pack's grid (one byte per voxel).
    std::vector<std::uint8_t> InputOccupancy(const FrameRef& f) const;

  private:
    std::shared_ptr<const pack::Pack> pack_;
    std::string variant_;
    std::filesystem::path root_;
    int downsample_;
    LabelDownscale rule_;
    GridSpec grid_;
    std::vector<FrameRef> frames_;
    std::map<std::string, io::KittiSequence> sequences_;
};

/// The frames of one epoch: `order` the frame (an index into the source) at each position,
/// `positions` each one's position in the whole epoch (they differ after ShardEpoch).
struct EpochOrder {
    std::vector<std::size_t> order, positions;
};
/// The seeded order of an epoch (identity without `shuffle`).
EpochOrder PlanEpoch(std::size_t frames, std::uint64_t seed, int epoch, bool shuffle);
/// Keeps rank `rank`'s share of `world`, as torch's DistributedSampler does: the order padded to a
/// multiple of `world` by repeating its first positions, then every world-th position from
/// `rank`. Every rank gets the same number; each sample keeps its position in the whole epoch (its
/// augmentation's key), so the samples do not depend on the number of processes.
void ShardEpoch(EpochOrder& e, int rank, int world);

/// The dataset of one epoch: frames in a seeded order, flips seeded per (epoch, position).
class EpochDataset : public torch::data::datasets::Dataset<EpochDataset> {
  public:
    EpochDataset(std::shared_ptr<const FrameSource> source, std::uint64_t seed, int epoch,
                 bool shuffle, bool flip);
    torch::data::Example<> get(std::size_t index) override;
    torch::optional<std::size_t> size() const override { return plan_.order.size(); }
    /// The frame (an index into the source) at each position of the epoch.
    const std::vector<std::size_t>& Order() const { return plan_.order; }
    /// ShardEpoch on this epoch (each sample keeps the flips of its position in the whole epoch).
    void Shard(int rank, int world);

  private:
    std::shared_ptr<const FrameSource> source_;
    EpochOrder plan_;
    std::uint64_t seed_;
    int epoch_;
    bool flip_;
};

}  // namespace occ::train
