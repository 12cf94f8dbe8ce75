#include "Data.hpp"

#include <algorithm>

#include "Downsample.hpp"
#include "occ/core/Error.hpp"
#include "occ/core/Random.hpp"
#include "occ/fusion/VoxelRelease.hpp"
#include "occ/io/Files.hpp"
#include "occ/io/VoxelIo.hpp"

namespace occ::train {

namespace fs = std::filesystem;

FrameSource::FrameSource(std::shared_ptr<const pack::Pack> pack, std::string variant,
                         const std::vector<std::string>& sequences, const fs::path& kitti_root,
                         int downsample, int max_frames, LabelDownscale rule)
    : pack_(std::move(pack)),
      variant_(std::move(variant)),
      root_(kitti_root),
      downsample_(downsample),
      rule_(rule) {
    grid_ = Coarsen(pack_->Grid(), downsample);
    const pack::VariantEntry& v = pack_->GetManifest().Variant(variant_);
    for (const std::string& s : sequences) {
        const auto it = v.frames.find(s);
        if (it == v.frames.end() || it->second.empty())
            Fail("pack ", pack_->GetManifest().pack_id, ": variant ", variant_,
                 " has no frames of sequence ", s);
        for (const pack::FrameEntry& e : it->second) frames_.push_back({s, e.frame});
        sequences_.emplace(s, io::KittiSequence::Open(root_ / "sequences" / s));
    }
    if (max_frames > 0 && frames_.size() > static_cast<std::size_t>(max_frames))
        frames_.resize(static_cast<std::size_t>(max_frames));
}

std::vector<std::uint8_t> FrameSource::InputOccupancy(const FrameRef& f) const {
    const io::KittiSequence& seq = sequences_.at(f.sequence);
    const fs::path bin = seq.VoxelPath(f.frame, "bin");
    std::error_code ec;
    if (fs::exists(bin, ec)) return io::ReadVoxelBits(bin, pack_->Grid());
    // No voxels/*.bin: the current scan alone, filtered and voxelized as the official tool does.
    return fusion::ScanOccupancy(seq, f.frame, pack_->Grid());
}

std::pair<torch::Tensor, torch::Tensor> FrameSource::Load(std::size_t i, bool flip_x,
                                                          bool flip_y) const {
    const FrameRef& f = frames_.at(i);
    const std::vector<std::uint8_t> labels = DownsampleLabels(
        pack_->ReadFrame(variant_, f.sequence, f.frame).labels, pack_->Grid(), downsample_, rule_);
    const std::vector<std::uint8_t> occ =
        DownsampleOccupancy(InputOccupancy(f), pack_->Grid(), downsample_);
    const auto nx = grid_.dims[0], ny = grid_.dims[1], nz = grid_.dims[2];
    torch::Tensor target =
        torch::from_blob(const_cast<std::uint8_t*>(labels.data()), {nx, ny, nz}, torch::kUInt8)
            .to(torch::kLong);
    torch::Tensor input =
        torch::from_blob(const_cast<std::uint8_t*>(occ.data()), {nx, ny, nz}, torch::kUInt8)
            .to(torch::kFloat)
            .permute({2, 0, 1})
            .contiguous();  // [Z, X, Y]
    if (flip_x) {
        target = target.flip({0});
        input = input.flip({1});
    }
    if (flip_y) {
        target = target.flip({1});
        input = input.flip({2});
    }
    return {input.contiguous(), target.contiguous()};
}

EpochOrder PlanEpoch(std::size_t frames, std::uint64_t seed, int epoch, bool shuffle) {
    EpochOrder e;
    e.order.resize(frames);
    for (std::size_t i = 0; i < frames; ++i) e.order[i] = i;
    if (shuffle) {
        Rng rng(CounterHash(seed, static_cast<std::uint64_t>(epoch), 0x73687566));  // "shuf"
        for (std::size_t i = e.order.size(); i > 1; --i) {
            const auto j = static_cast<std::size_t>(rng.UniformInt(0, static_cast<int>(i) - 1));
            std::swap(e.order[i - 1], e.order[j]);
        }
    }
    e.positions.resize(frames);
    for (std::size_t i = 0; i < frames; ++i) e.positions[i] = i;
    return e;
}

void ShardEpoch(EpochOrder& e, int rank, int world) {
    if (world <= 1 || e.order.empty()) return;
    const std::size_t w = static_cast<std::size_t>(world);
    const std::size_t total = (e.order.size() + w - 1) / w * w;
    EpochOrder out;
    for (std::size_t p = static_cast<std::size_t>(rank); p < total; p += w) {
        const std::size_t q = p % e.order.size();  // padding repeats the first positions
        out.order.push_back(e.order[q]);
        out.positions.push_back(q);
    }
    e = std::move(out);
}

EpochDataset::EpochDataset(std::shared_ptr<const FrameSource> source, std::uint64_t seed, int epoch,
                           bool shuffle, bool flip)
    : source_(std::move(source)),
      plan_(PlanEpoch(source_->Size(), seed, epoch, shuffle)),
      seed_(seed),
      epoch_(epoch),
      flip_(flip) {}

void EpochDataset::Shard(int rank, int world) { ShardEpoch(plan_, rank, world); }

torch::data::Example<> EpochDataset::get(std::size_t index) {
    const std::uint64_t h = CounterHash(seed_, static_cast<std::uint64_t>(epoch_),
                                        plan_.positions.at(index), 0x666c6970);  // "flip"
    auto [input, target] =
        source_->Load(plan_.order.at(index), flip_ && (h & 1u) != 0, flip_ && (h & 2u) != 0);
    return {input, target};
}

}  // namespace occ::train
