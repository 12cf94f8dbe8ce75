#include "Losses.hpp"

#include <cmath>

#include "occ/core/Error.hpp"

namespace occ::train {

namespace F = torch::nn::functional;

torch::Tensor WeightedCrossEntropy::operator()(const torch::Tensor& logits,
                                               const torch::Tensor& target) const {
    auto options = F::CrossEntropyFuncOptions().ignore_index(kIgnoreIndex);
    if (weights_.defined()) options = options.weight(weights_.to(logits.device()));
    return F::cross_entropy(logits, target, options);
}

namespace {

// Evaluated voxels as rows: probabilities [N, K] and targets [N].
std::pair<torch::Tensor, torch::Tensor> Evaluated(const torch::Tensor& logits,
                                                  const torch::Tensor& target) {
    const std::int64_t k = logits.size(1);
    const torch::Tensor flat = logits.movedim(1, -1).reshape({-1, k});
    const torch::Tensor t = target.reshape({-1});
    const torch::Tensor keep = t != kIgnoreIndex;
    return {torch::softmax(flat.index({keep}), 1), t.index({keep})};
}

// -log(a / b) with guarded denominators: terms whose denominator is 0 are left out.
torch::Tensor NegLogRatio(const torch::Tensor& num, const torch::Tensor& den) {
    if (den.item<float>() <= 0.0f) return torch::zeros({}, num.options());
    return -torch::log(num / den);
}

}  // namespace

torch::Tensor GeoScalLoss(const torch::Tensor& logits, const torch::Tensor& target) {
    auto [p, y] = Evaluated(logits, target);
    if (y.numel() == 0) return torch::zeros({}, logits.options());
    const torch::Tensor empty = p.select(1, 0);
    const torch::Tensor q = 1 - empty;
    const torch::Tensor t = (y != 0).to(p.dtype());
    return NegLogRatio((q * t).sum(), q.sum()) + NegLogRatio((q * t).sum(), t.sum()) +
           NegLogRatio(((1 - t) * empty).sum(), (1 - t).sum());
}

torch::Tensor SemScalLoss(const torch::Tensor& logits, const torch::Tensor& target) {
    auto [p, y] = Evaluated(logits, target);
    torch::Tensor total = torch::zeros({}, logits.options());
    int present = 0;
    for (std::int64_t c = 0; c < p.size(1); ++c) {
        const torch::Tensor t = (y == c).to(p.dtype());
        if (t.sum().item<float>() <= 0.0f) continue;
        const torch::Tensor pc = p.select(1, c);
        total = total + NegLogRatio((pc * t).sum(), pc.sum()) +
                NegLogRatio((pc * t).sum(), t.sum()) +
                NegLogRatio(((1 - pc) * (1 - t)).sum(), (1 - t).sum());
        ++present;
    }
    return present == 0 ? total : total / present;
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
    if (sem_scal) loss = loss + SemScalLoss(logits, target);
    if (geo_scal) loss = loss + GeoScalLoss(logits, target);
    return loss;
}

}  // namespace occ::train
