#pragma once

// What a training run reads, for either kind of backbone: LiDAR models the input occupancy of
// each frame (Data.hpp), camera models its image, geometry and depth targets (CameraData.hpp).
// The trainer sees batches and validation frames only.
#include <torch/torch.h>

#include <functional>
#include <memory>

#include "Config.hpp"
#include "Data.hpp"
#include "Downsample.hpp"
#include "Model.hpp"

namespace occ::train {

/// One training batch, on the device.
struct TrainBatch {
    ModelInput input;
    torch::Tensor target;              ///< [B, X, Y, Z] int64 at the training grid, 255 ignored
    torch::Tensor depth;               ///< [B, h, w] int64 depth bins (camera data), else undefined
    std::vector<std::int64_t> frames;  ///< training-set indices of the samples
};

class RunData {
  public:
    virtual ~RunData() = default;
    virtual std::size_t TrainSize() const = 0;
    virtual std::size_t ValidSize() const = 0;  ///< 0 without valid sequences
    virtual const GridSpec& Grid() const = 0;   ///< the training grid
    /// The number of samples of this rank in an epoch (what Epoch hands out).
    virtual std::size_t EpochSize(int rank, int world) const;
    /// This rank's batches of `epoch` in order (ShardEpoch's share, augmented), each handed to
    /// `each` on `device`.
    virtual void Epoch(int epoch, int rank, int world, const torch::Device& device,
                       const std::function<void(TrainBatch&)>& each) const = 0;
    /// Valid frame i without augmentation: the input as a batch of one and the target [X, Y, Z]
    /// uint8 at the training grid.
    virtual std::pair<ModelInput, torch::Tensor> Valid(std::size_t i) const = 0;
    virtual FrameRef ValidFrame(std::size_t i) const = 0;
};

/// The run's data for `config` on `pack` and the SemanticKITTI root `input`: images when
/// `camera` (the backbone reads them), else occupancy.
std::unique_ptr<RunData> MakeRunData(const TrainConfig& config,
                                     std::shared_ptr<const pack::Pack> pack,
                                     const std::filesystem::path& input, bool camera);

/// A batch of labels [B, X, Y, Z] (int64 train ids, 255 ignored, on any device) at `grid`,
/// coarsened by `factor` with `rule`, on `device`.
torch::Tensor DownsampleTargets(const torch::Tensor& target, const GridSpec& grid, int factor,
                                LabelDownscale rule, const torch::Device& device);

}  // namespace occ::train
