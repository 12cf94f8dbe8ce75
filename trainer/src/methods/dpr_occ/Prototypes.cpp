#include "methods/dpr_occ/Prototypes.hpp"

#include <ATen/Parallel.h>

#include <limits>

namespace occ::train::dpr {

namespace {

// [B, C, ...] -> [B, V, C] rows (one per voxel).
torch::Tensor Rows(const torch::Tensor& t) { return t.flatten(2).transpose(1, 2); }

// The CPU path of TopTwoMargin: a running top-2 and argmax updated class by class across the
// voxels (contiguous, so it vectorises; torch::topk along the strided class axis is several times
// slower). Ties keep the lower class as the argmax.
std::pair<torch::Tensor, torch::Tensor> TopTwoMarginCpu(const torch::Tensor& probs) {
    const torch::Tensor p = probs.contiguous();
    const std::int64_t b = p.size(0), k = p.size(1), v = p.size(2);
    torch::Tensor top1 = torch::empty({b, v}, p.options());
    torch::Tensor top2 = torch::full({b, v}, -std::numeric_limits<float>::infinity(), p.options());
    torch::Tensor arg = torch::zeros({b, v}, p.options().dtype(torch::kLong));
    const float* in = p.data_ptr<float>();
    float* f1 = top1.data_ptr<float>();
    float* f2 = top2.data_ptr<float>();
    std::int64_t* a = arg.data_ptr<std::int64_t>();
    at::parallel_for(0, b * v, 8192, [&](std::int64_t begin, std::int64_t end) {
        // [begin, end) may span scenes: walk it scene by scene.
        for (std::int64_t t = begin; t < end;) {
            const std::int64_t s = t / v, stop = std::min(end, (s + 1) * v);
            const float* col = in + s * k * v - s * v;  // col[c * v + t] = probs[s][c][t - s v]
            for (std::int64_t i = t; i < stop; ++i) f1[i] = col[i];
            for (std::int64_t c = 1; c < k; ++c) {
                const float* row = col + c * v;
                for (std::int64_t i = t; i < stop; ++i) {
                    const float x = row[i];
                    const bool up = x > f1[i];
                    f2[i] = up ? f1[i] : std::max(f2[i], x);
                    f1[i] = up ? x : f1[i];
                    a[i] = up ? c : a[i];
                }
            }
            t = stop;
        }
    });
    return {top1 - top2, arg};
}

}  // namespace

std::pair<torch::Tensor, torch::Tensor> TopTwoMargin(const torch::Tensor& probs) {
    torch::NoGradGuard no_grad;
    if (probs.device().is_cpu() && probs.scalar_type() == torch::kFloat)
        return TopTwoMarginCpu(probs);
    const auto [top, cls] = probs.topk(2, 1);
    return {top.select(1, 0) - top.select(1, 1), cls.select(1, 0)};
}

ScenePrototypes ComputeScenePrototypes(const torch::Tensor& features, const torch::Tensor& probs,
                                       const std::string& assign, double margin) {
    torch::NoGradGuard no_grad;
    const std::int64_t b = features.size(0), f = features.size(1), k = probs.size(1);
    const torch::Tensor p = probs.flatten(2);  // [B, K, V]
    const std::int64_t v = p.size(2);
    const auto [margin_v, top1] = TopTwoMargin(p);  // [B, V]
    torch::Tensor keep = torch::ones({b, v}, torch::dtype(torch::kBool).device(p.device()));
    if (assign == "margin") keep = margin_v > margin;
    // One index_add over rows b * K + c; voxels left out go to a spare row b * K.
    const torch::Tensor scene_offset =
        torch::arange(b, torch::dtype(torch::kLong).device(p.device())).unsqueeze(1) * k;
    const torch::Tensor row =
        torch::where(keep, top1 + scene_offset, torch::full_like(scene_offset, b * k));
    const torch::Tensor feats = Rows(features).reshape({b * v, f});
    const torch::Tensor flat = row.reshape({-1});
    const torch::Tensor sums =
        torch::zeros({b * k + 1, f}, features.options()).index_add_(0, flat, feats);
    const torch::Tensor counts = torch::zeros({b * k + 1}, features.options())
                                     .index_add_(0, flat, torch::ones({b * v}, features.options()));
    ScenePrototypes out;
    const torch::Tensor s = sums.narrow(0, 0, b * k).view({b, k, f});
    const torch::Tensor n = counts.narrow(0, 0, b * k).view({b, k});
    out.scene = s / n.clamp_min(1).unsqueeze(2);
    out.scene_present = n > 0;
    const torch::Tensor bn = n.sum(0);
    out.batch_sum = s.sum(0);
    out.batch_count = bn;
    out.batch = out.batch_sum / bn.clamp_min(1).unsqueeze(1);
    out.batch_present = bn > 0;
    out.argmax = top1;
    return out;
}

void ReduceBatchPrototypes(ScenePrototypes& p,
                           const std::function<void(torch::Tensor&)>& all_reduce_sum) {
    torch::NoGradGuard no_grad;
    const std::int64_t f = p.batch_sum.size(1);
    torch::Tensor both = torch::cat({p.batch_sum, p.batch_count.unsqueeze(1)}, 1).contiguous();
    all_reduce_sum(both);
    p.batch_sum = both.narrow(1, 0, f);
    p.batch_count = both.select(1, f);
    p.batch = p.batch_sum / p.batch_count.clamp_min(1).unsqueeze(1);
    p.batch_present = p.batch_count > 0;
}

PrototypeBank::PrototypeBank(std::int64_t classes, std::int64_t dims, double momentum,
                             const torch::Device& device)
    : table_(torch::zeros({classes, dims}, torch::dtype(torch::kFloat).device(device))),
      initialised_(torch::zeros({classes}, torch::dtype(torch::kBool).device(device))),
      momentum_(momentum) {}

void PrototypeBank::Update(const ScenePrototypes& p) {
    torch::NoGradGuard no_grad;
    const torch::Tensor batch = p.batch.to(table_.dtype());
    const torch::Tensor ema = (1 - momentum_) * table_ + momentum_ * batch;
    const torch::Tensor fresh = p.batch_present & ~initialised_;
    const torch::Tensor seen = p.batch_present & initialised_;
    table_ = torch::where(fresh.unsqueeze(1), batch, torch::where(seen.unsqueeze(1), ema, table_));
    initialised_ = initialised_ | p.batch_present;
}

std::pair<torch::Tensor, torch::Tensor> PrototypeBank::Fuse(const ScenePrototypes& p,
                                                            double mix) const {
    torch::NoGradGuard no_grad;
    const torch::Tensor scene = p.scene;  // [B, K, F]
    const torch::Tensor bank = table_.to(scene.dtype()).unsqueeze(0).expand_as(scene);
    const torch::Tensor in_scene = p.scene_present.unsqueeze(2);           // [B, K, 1]
    const torch::Tensor in_bank = initialised_.unsqueeze(0).unsqueeze(2);  // [1, K, 1]
    const torch::Tensor both = (1 - mix) * scene + mix * bank;
    const torch::Tensor fused =
        torch::where(in_scene & in_bank, both, torch::where(in_scene, scene, bank));
    return {fused, p.scene_present | initialised_.unsqueeze(0)};
}

void PrototypeBank::Save(torch::serialize::OutputArchive& archive) const {
    archive.write("prototype_table", table_);
    archive.write("prototype_initialised", initialised_);
}

void PrototypeBank::Load(torch::serialize::InputArchive& archive, const torch::Device& device) {
    archive.read("prototype_table", table_);
    archive.read("prototype_initialised", initialised_);
    table_ = table_.to(device);
    initialised_ = initialised_.to(device);
}

torch::Tensor CosineSimilarity(const torch::Tensor& features, const torch::Tensor& prototypes,
                               const torch::Tensor& valid) {
    torch::NoGradGuard no_grad;
    namespace F = torch::nn::functional;
    const torch::Tensor f = features.flatten(2);  // [B, F, V]
    // 1 / |f| from the sum of squares (torch::norm over the strided feature axis is 50x slower).
    const torch::Tensor f_norm = f * (f * f).sum(1, true).clamp_min(1e-24).rsqrt();
    const torch::Tensor p = F::normalize(prototypes, F::NormalizeFuncOptions().dim(-1).eps(1e-12));
    torch::Tensor s = torch::bmm(p, f_norm);  // [B, K, V]
    s.masked_fill_(~valid.unsqueeze(2), -2.0);
    std::vector<std::int64_t> shape = features.sizes().vec();
    shape[1] = prototypes.size(1);
    return s.view(shape);
}

}  // namespace occ::train::dpr
