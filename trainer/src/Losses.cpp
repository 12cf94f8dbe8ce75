#include "Losses.hpp"

#include <cmath>

#include "occ/core/Error.hpp"

namespace occ::train {

namespace F = torch::nn::functional;

torch::Tensor SafeTarget(const torch::Tensor& target) {
    return torch::where(target == kIgnoreIndex, torch::zeros_like(target), target);
}

torch::Tensor EvaluatedMask(const torch::Tensor& target, torch::ScalarType dtype) {
    return (target != kIgnoreIndex).to(dtype);
}

torch::Tensor WeightedMean(const torch::Tensor& per_voxel, const torch::Tensor& target,
                           const torch::Tensor& weights) {
    torch::Tensor w = EvaluatedMask(target, per_voxel.scalar_type());
    if (weights.defined()) {
        const torch::Tensor wy = weights.to(per_voxel.device(), per_voxel.scalar_type())
                                     .index_select(0, SafeTarget(target).reshape({-1}))
                                     .view(target.sizes());
        w = w * wy;
    }
    // clamp_min: no evaluated voxel gives 0 / tiny = 0, not NaN.
    return (per_voxel * w).sum() / w.sum().clamp_min(1e-30);
}

namespace {

torch::Tensor Pick(const torch::Tensor& t, const torch::Tensor& y) {
    return t.gather(1, y.unsqueeze(1)).squeeze(1);
}

}  // namespace

torch::Tensor VoxelCe(const torch::Tensor& z, const torch::Tensor& y) {
    return -Pick(torch::log_softmax(z, 1), y);
}

torch::Tensor VoxelNce(const torch::Tensor& z, const torch::Tensor& y) {
    const torch::Tensor logp = torch::log_softmax(z, 1);
    return Pick(logp, y) / logp.sum(1);
}

torch::Tensor VoxelAgce(const torch::Tensor& z, const torch::Tensor& y, double a, double q) {
    const torch::Tensor py = Pick(torch::softmax(z, 1), y);
    return (std::pow(a + 1.0, q) - torch::pow(a + py, q)) / q;
}

torch::Tensor VoxelNnce(const torch::Tensor& z, const torch::Tensor& y, double min_prob) {
    // ANL's NNCE: the log-probabilities shifted by A = -log(min_prob) so that every t_k >= 0.
    const torch::Tensor t =
        -std::log(min_prob) + torch::log(torch::softmax(z, 1).clamp(min_prob, 1.0));
    return 1.0 - Pick(t, y) / t.sum(1);
}

torch::Tensor VoxelAmse(const torch::Tensor& z, const torch::Tensor& y, double a) {
    // (1/K) sum_k (p_k - a [k = y])^2 without a one-hot: the y term expands to -2 a p_y + a^2.
    const torch::Tensor p = torch::softmax(z, 1);
    const auto k = static_cast<double>(z.size(1));
    return (p.square().sum(1) - 2.0 * a * Pick(p, y) + a * a) / k;
}

torch::Tensor VoxelVce(const torch::Tensor& z, const torch::Tensor& y, double a) {
    return -torch::log(a + Pick(torch::softmax(z, 1), y));
}

torch::Tensor VoxelNtd(const torch::Tensor& student, const torch::Tensor& teacher,
                       const torch::Tensor& y, double tau) {
    // "Removing" class y: its logit becomes so negative that its probability is exactly 0 at both
    // ends, and 0 * (log q - log p) = 0 since both logs are the same huge negative number. The
    // scatter also cuts the gradient to the removed logit, as FedNTD's gather of the others does.
    const torch::Tensor idx = y.unsqueeze(1);
    const double removed = -1e9;
    const torch::Tensor zs = student.scatter(1, idx, removed) / tau;
    const torch::Tensor zt = teacher.detach().scatter(1, idx, removed) / tau;
    const torch::Tensor log_q = torch::log_softmax(zt, 1);
    const torch::Tensor log_p = torch::log_softmax(zs, 1);
    return tau * tau * (log_q.exp() * (log_q - log_p)).sum(1);
}

torch::Tensor SemanticLoss::Term(const torch::Tensor& /*z*/, const torch::Tensor& /*y*/) const {
    Fail("loss '", Name(), "' has no per-element term; it cannot train a head that reduces its ",
         "own terms (ProtoOcc's query classes)");
}

torch::Tensor WeightedCrossEntropy::operator()(const torch::Tensor& logits,
                                               const torch::Tensor& target) const {
    auto options = F::CrossEntropyFuncOptions().ignore_index(kIgnoreIndex);
    if (weights_.defined()) options = options.weight(weights_.to(logits.device(), logits.dtype()));
    return F::cross_entropy(logits, target, options);
}

torch::Tensor VoxelTermLoss::operator()(const torch::Tensor& logits,
                                        const torch::Tensor& target) const {
    return WeightedMean(term_(logits, SafeTarget(target)), target, weights_);
}

namespace {

// MonoScene's F.binary_cross_entropy(ratio, 1) = -max(log ratio, -100), for a guarded ratio:
// terms with an empty denominator are 0. The safe denominator and the clamp before the log keep
// the gradient finite (no 0 / 0 through the branch torch::where does not take).
torch::Tensor NegLogRatio(const torch::Tensor& num, const torch::Tensor& den) {
    const torch::Tensor ok = den > 0;
    const torch::Tensor ratio = num / torch::where(ok, den, torch::ones_like(den));
    const torch::Tensor term = -torch::log(ratio.clamp_min(std::exp(-100.0)));
    return torch::where(ok, term, torch::zeros_like(term));
}

}  // namespace

torch::Tensor GeoScalLoss(const torch::Tensor& logits, const torch::Tensor& target) {
    const torch::Tensor m = EvaluatedMask(target, logits.scalar_type());
    const torch::Tensor empty = torch::softmax(logits, 1).select(1, 0);
    const torch::Tensor q = (1 - empty) * m;
    const torch::Tensor t = (target != 0).to(logits.scalar_type()) * m;
    const torch::Tensor hit = (q * t).sum();
    return NegLogRatio(hit, q.sum()) + NegLogRatio(hit, t.sum()) +
           NegLogRatio(((m - t) * empty).sum(), (m - t).sum());
}

torch::Tensor SemScalLoss(const torch::Tensor& logits, const torch::Tensor& target) {
    // Per-class sums from one gather and two scatter-adds (no one-hot, no host sync):
    // P_c = true_c / all_c, R_c = true_c / n_c, S_c = ((N - n_c) - (all_c - true_c)) / (N - n_c).
    const std::int64_t k = logits.size(1);
    const torch::Tensor m = EvaluatedMask(target, logits.scalar_type()).reshape({-1});
    const torch::Tensor safe = SafeTarget(target);
    const torch::Tensor y = safe.reshape({-1});
    const torch::Tensor p = torch::softmax(logits, 1);
    std::vector<std::int64_t> voxel_dims = {0};
    for (std::int64_t d = 2; d < logits.dim(); ++d) voxel_dims.push_back(d);
    const torch::Tensor all = (p * m.view(target.sizes()).unsqueeze(1)).sum(voxel_dims);
    const torch::Tensor py = Pick(p, safe).reshape({-1}) * m;
    const torch::Tensor zeros = torch::zeros({k}, logits.options());
    const torch::Tensor hit = zeros.scatter_add(0, y, py);
    const torch::Tensor n = zeros.scatter_add(0, y, m);
    const torch::Tensor rest = m.sum() - n;
    const torch::Tensor per_class =
        NegLogRatio(hit, all) + NegLogRatio(hit, n) + NegLogRatio(rest - (all - hit), rest);
    const torch::Tensor present = (n > 0).to(logits.scalar_type());
    return (per_class * present).sum() / present.sum().clamp_min(1.0);
}

torch::Tensor ClassWeights(const std::array<std::int64_t, 20>& counts) {
    std::vector<float> w(counts.size());
    for (std::size_t c = 0; c < counts.size(); ++c)
        w[c] = counts[c] > 0
                   ? static_cast<float>(1.0 / std::log(static_cast<double>(counts[c]) + 0.001))
                   : 0.0f;
    return torch::tensor(w);
}

torch::Tensor BaseLoss::operator()(const torch::Tensor& logits, const torch::Tensor& target,
                                   const std::vector<torch::Tensor>& aux_logits,
                                   const std::vector<torch::Tensor>& aux_targets) const {
    if (aux_logits.size() != aux_targets.size())
        Fail("BaseLoss: ", aux_logits.size(), " heads but ", aux_targets.size(), " targets");
    torch::Tensor loss = (*semantic)(logits, target);
    for (std::size_t s = 0; s < aux_logits.size(); ++s)
        loss = loss + (*semantic)(aux_logits[s], aux_targets[s]);
    // LMSCNet's compute_loss: (loss_1_1 + loss_1_2 + loss_1_4 + loss_1_8) / 4.
    loss = loss * (semantic_weight / static_cast<double>(1 + aux_logits.size()));
    if (sem_scal) loss = loss + SemScalLoss(logits, target);
    if (geo_scal) loss = loss + GeoScalLoss(logits, target);
    return loss;
}

}  // namespace occ::train
