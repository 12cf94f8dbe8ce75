#include "RunData.hpp"

#include <exception>
#include <thread>

#include "CameraData.hpp"
#include "occ/core/Error.hpp"

namespace occ::train {

namespace fs = std::filesystem;

std::size_t RunData::EpochSize(int rank, int world) const {
    EpochOrder e = PlanEpoch(TrainSize(), 0, 1, false);
    ShardEpoch(e, rank, world);
    return e.order.size();
}

torch::Tensor DownsampleTargets(const torch::Tensor& target, const GridSpec& grid, int factor,
                                LabelDownscale rule, const torch::Device& device) {
    if (factor == 1) return target.to(device);
    const GridSpec coarse = Coarsen(grid, factor);
    const torch::Tensor cpu = target.to(torch::kCPU).to(torch::kUInt8).contiguous();
    std::vector<torch::Tensor> batch;
    for (std::int64_t b = 0; b < cpu.size(0); ++b) {
        const torch::Tensor one = cpu[b].contiguous();
        const std::vector<std::uint8_t> labels(one.data_ptr<std::uint8_t>(),
                                               one.data_ptr<std::uint8_t>() + one.numel());
        std::vector<std::uint8_t> d = DownsampleLabels(labels, grid, factor, rule);
        batch.push_back(torch::from_blob(d.data(), {coarse.dims[0], coarse.dims[1], coarse.dims[2]},
                                         torch::kUInt8)
                            .to(torch::kLong));
    }
    return torch::stack(batch).to(device);
}

namespace {

// Occupancy grids (Data.hpp) through LibTorch's data loader.
class LidarData : public RunData {
  public:
    LidarData(const TrainConfig& c, std::shared_ptr<const pack::Pack> pack, const fs::path& input)
        : config_(c) {
        const LabelDownscale rule = ParseLabelDownscale(c.label_downscale);
        train_ = std::make_shared<const FrameSource>(pack, c.train_variant, c.train_sequences,
                                                     input, c.downsample, c.max_train_frames, rule);
        if (!c.valid_sequences.empty())
            valid_ =
                std::make_shared<const FrameSource>(pack, c.valid_variant, c.valid_sequences, input,
                                                    c.downsample, c.max_valid_frames, rule);
    }
    std::size_t TrainSize() const override { return train_->Size(); }
    std::size_t ValidSize() const override { return valid_ ? valid_->Size() : 0; }
    const GridSpec& Grid() const override { return train_->TrainGrid(); }

    void Epoch(int epoch, int rank, int world, const torch::Device& device,
               const std::function<void(TrainBatch&)>& each) const override {
        EpochDataset dataset(train_, config_.seed, epoch, true, config_.flip);
        dataset.Shard(rank, world);
        const std::vector<std::size_t> order = dataset.Order();
        auto loader = torch::data::make_data_loader<torch::data::samplers::SequentialSampler>(
            std::move(dataset).map(torch::data::transforms::Stack<>()),
            torch::data::DataLoaderOptions()
                .batch_size(static_cast<std::size_t>(config_.batch_size))
                .workers(static_cast<std::size_t>(config_.workers)));
        std::size_t at = 0;
        for (auto& batch : *loader) {
            TrainBatch b;
            for (std::int64_t i = 0; i < batch.data.size(0); ++i)
                b.frames.push_back(static_cast<std::int64_t>(order.at(at++)));
            b.input = ModelInput(batch.data.to(device));
            b.target = batch.target.to(device);
            each(b);
        }
    }

    std::pair<ModelInput, torch::Tensor> Valid(std::size_t i) const override {
        auto [input, target] = valid_->Load(i);
        return {ModelInput(input.unsqueeze(0)), target.to(torch::kUInt8).contiguous()};
    }
    FrameRef ValidFrame(std::size_t i) const override { return valid_->Frame(i); }

  private:
    TrainConfig config_;
    std::shared_ptr<const FrameSource> train_, valid_;
};

// Images, their geometry and the LiDAR depth targets (CameraData.hpp), loaded by `workers`
// threads per batch; labels coarsened to the training grid.
class CameraRunData : public RunData {
  public:
    CameraRunData(const TrainConfig& c, std::shared_ptr<const pack::Pack> pack,
                  const fs::path& input)
        : config_(c),
          rule_(ParseLabelDownscale(c.label_downscale)),
          pack_grid_(pack->Grid()),
          grid_(Coarsen(pack->Grid(), c.downsample)) {
        train_ = std::make_unique<CameraFrameSource>(pack, c.train_variant, c.train_sequences,
                                                     input, c.camera, c.max_train_frames);
        if (!c.valid_sequences.empty())
            valid_ = std::make_unique<CameraFrameSource>(pack, c.valid_variant, c.valid_sequences,
                                                         input, c.camera, c.max_valid_frames);
    }
    std::size_t TrainSize() const override { return train_->Size(); }
    std::size_t ValidSize() const override { return valid_ ? valid_->Size() : 0; }
    const GridSpec& Grid() const override { return grid_; }

    // A last batch of one sample is left out: the depth net's BatchNorm1d over the camera numbers
    // cannot train on one (as PyTorch, LibTorch refuses it).
    std::size_t EpochSize(int rank, int world) const override {
        const std::size_t n = RunData::EpochSize(rank, world);
        const auto batch = static_cast<std::size_t>(config_.batch_size);
        return n > 1 && n % batch == 1 ? n - 1 : n;
    }

    void Epoch(int epoch, int rank, int world, const torch::Device& device,
               const std::function<void(TrainBatch&)>& each) const override {
        EpochOrder e = PlanEpoch(train_->Size(), config_.seed, epoch, true);
        ShardEpoch(e, rank, world);
        const auto batch = static_cast<std::size_t>(config_.batch_size);
        const std::size_t size = EpochSize(rank, world);
        for (std::size_t first = 0; first < size; first += batch) {
            const std::size_t n = std::min(batch, size - first);
            std::vector<CameraSample> samples(n);
            Load(n, [&](std::size_t k) {
                samples[k] = train_->Load(e.order[first + k], true,
                                          CameraKey(config_.seed, epoch, e.positions[first + k]));
            });
            TrainBatch b = ToBatch(Collate(samples), device);
            for (std::size_t k = 0; k < n; ++k)
                b.frames.push_back(static_cast<std::int64_t>(e.order[first + k]));
            each(b);
        }
    }

    std::pair<ModelInput, torch::Tensor> Valid(std::size_t i) const override {
        const TrainBatch b = ToBatch(Collate({valid_->Load(i, false, 0)}), torch::kCPU);
        return {b.input, b.target[0].to(torch::kUInt8).contiguous()};
    }
    FrameRef ValidFrame(std::size_t i) const override {
        const auto& [sequence, frame] = valid_->Frame(i);
        return {sequence, frame};
    }

  private:
    // Runs load(0 .. n-1) on up to `workers` threads (0: this one); the first failure is rethrown.
    void Load(std::size_t n, const std::function<void(std::size_t)>& load) const {
        const std::size_t threads =
            std::min<std::size_t>(n, static_cast<std::size_t>(std::max(1, config_.workers)));
        if (config_.workers <= 1 || threads <= 1) {
            for (std::size_t k = 0; k < n; ++k) load(k);
            return;
        }
        std::vector<std::exception_ptr> failures(threads);
        std::vector<std::thread> pool;
        for (std::size_t t = 0; t < threads; ++t)
            pool.emplace_back([&, t] {
                try {
                    for (std::size_t k = t; k < n; k += threads) load(k);
                } catch (...) {
                    failures[t] = std::current_exception();
                }
            });
        for (std::thread& th : pool) th.join();
        for (const std::exception_ptr& f : failures)
            if (f) std::rethrow_exception(f);
    }

    TrainBatch ToBatch(const CameraBatch& c, const torch::Device& device) const {
        TrainBatch b;
        b.input.image = c.image;
        b.input.p2 = c.p2;
        b.input.lidar2cam = c.lidar2cam;
        b.input.post_rot = c.post_rot;
        b.input.post_tran = c.post_tran;
        b.input.bda = c.bda;
        b.input = b.input.To(device);
        b.target = DownsampleTargets(c.labels, pack_grid_, config_.downsample, rule_, device);
        b.depth = c.depth.to(device);
        return b;
    }

    TrainConfig config_;
    LabelDownscale rule_;
    GridSpec pack_grid_, grid_;
    std::unique_ptr<CameraFrameSource> train_, valid_;
};

}  // namespace

std::unique_ptr<RunData> MakeRunData(const TrainConfig& config,
                                     std::shared_ptr<const pack::Pack> pack, const fs::path& input,
                                     bool camera) {
    if (camera) return std::make_unique<CameraRunData>(config, std::move(pack), input);
    return std::make_unique<LidarData>(config, std::move(pack), input);
}

}  // namespace occ::train
