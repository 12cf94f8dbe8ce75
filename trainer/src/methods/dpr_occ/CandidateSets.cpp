#include "methods/dpr_occ/CandidateSets.hpp"

#include "Losses.hpp"

namespace occ::train::dpr {

torch::Tensor TopKMask(const torch::Tensor& scores, int k) {
    torch::NoGradGuard no_grad;
    const auto idx = std::get<1>(scores.topk(std::min<std::int64_t>(k, scores.size(1)), 1));
    return torch::zeros(scores.sizes(), scores.options().dtype(torch::kBool))
        .scatter_(1, idx, true);
}

torch::Tensor CandidateMask(const torch::Tensor& teacher_probs, const torch::Tensor& similarity,
                            int k) {
    torch::Tensor mask;
    if (teacher_probs.defined()) mask = TopKMask(teacher_probs, k);
    if (similarity.defined()) {
        const torch::Tensor s = TopKMask(similarity, k);
        mask = mask.defined() ? (mask | s) : s;
    }
    return mask;
}

namespace {

// Mean of a per-voxel value over the evaluated voxels.
torch::Tensor EvaluatedMean(const torch::Tensor& per_voxel, const torch::Tensor& target) {
    return WeightedMean(per_voxel, target, torch::Tensor());
}

}  // namespace

torch::Tensor PartialLabelLoss(const torch::Tensor& logits, const torch::Tensor& candidates,
                               const torch::Tensor& target) {
    const torch::Tensor in = candidates.to(logits.scalar_type());
    const torch::Tensor logp = torch::log_softmax(logits, 1);
    const torch::Tensor per_voxel = -(logp * in).sum(1) / in.sum(1).clamp_min(1);
    return EvaluatedMean(per_voxel, target);
}

torch::Tensor NegativeLabelLoss(const torch::Tensor& logits, const torch::Tensor& candidates,
                                const torch::Tensor& target) {
    const torch::Tensor out = (~candidates).to(logits.scalar_type());
    const torch::Tensor p = torch::softmax(logits, 1).clamp_max(1.0 - 1e-6);
    const torch::Tensor per_voxel = -(torch::log1p(-p) * out).sum(1) / out.sum(1).clamp_min(1);
    return EvaluatedMean(per_voxel, target);
}

}  // namespace occ::train::dpr
