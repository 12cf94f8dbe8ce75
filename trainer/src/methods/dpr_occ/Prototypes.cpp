#include "methods/dpr_occ/Prototypes.hpp"

namespace occ::train::dpr {

namespace {

// [B, C, ...] -> [B, V, C] rows (one per voxel).
torch::Tensor Rows(const torch::Tensor& t) { return t.flatten(2).transpose(1, 2); }

}  // namespace

ScenePrototypes ComputeScenePrototypes(const torch::Tensor& features, const torch::Tensor& probs,
                                       const std::string& assign, double margin) {
    torch::NoGradGuard no_grad;
    const std::int64_t b = features.size(0), f = features.size(1), k = probs.size(1);
    const torch::Tensor p = probs.flatten(2);  // [B, K, V]
    const std::int64_t v = p.size(2);
    const auto [top, cls] = p.topk(2, 1);  // [B, 2, V]
    torch::Tensor keep = torch::ones({b, v}, torch::dtype(torch::kBool).device(p.device()));
    if (assign == "margin") keep = (top.select(1, 0) - top.select(1, 1)) > margin;
    // One index_add over rows b * K + c; voxels left out go to a spare row b * K.
    const torch::Tensor scene_offset =
        torch::arange(b, torch::dtype(torch::kLong).device(p.device())).unsqueeze(1) * k;
    const torch::Tensor row =
        torch::where(keep, cls.select(1, 0) + scene_offset, torch::full_like(scene_offset, b * k));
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
    out.batch = s.sum(0) / bn.clamp_min(1).unsqueeze(1);
    out.batch_present = bn > 0;
    return out;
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
    const auto norm = F::NormalizeFuncOptions().dim(-1).eps(1e-12);
    const torch::Tensor f = F::normalize(Rows(features), norm);  // [B, V, F]
    const torch::Tensor p = F::normalize(prototypes, norm);      // [B, K, F]
    torch::Tensor s = torch::bmm(p, f.transpose(1, 2));          // [B, K, V]
    s = torch::where(valid.unsqueeze(2), s, torch::full_like(s, -2.0));
    std::vector<std::int64_t> shape = features.sizes().vec();
    shape[1] = prototypes.size(1);
    return s.view(shape);
}

}  // namespace occ::train::dpr
