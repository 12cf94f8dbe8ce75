#include "methods/dpr_occ/CandidateSets.hpp"

#include <ATen/Parallel.h>

#include <limits>
#include <vector>

#include "Losses.hpp"
#include "occ/core/Error.hpp"

namespace occ::train::dpr {

namespace {

// The CPU path. torch::topk along the class axis costs about 200 ns a voxel on this layout
// ([B, K, V], classes V apart). Here each class's rank is counted, for a block of voxels at a time
// and across the voxels (contiguous, so the compiler vectorises it):
// rank_c = #{j < c : s_j >= s_c} + #{j > c : s_j > s_c}, and c is a candidate when rank_c < k.
// Ties therefore keep the lower class.
torch::Tensor TopKMaskCpu(const torch::Tensor& scores, int k) {
    constexpr std::int64_t kBlock = 512;
    const torch::Tensor s = scores.contiguous();
    const std::int64_t b_count = s.size(0), classes = s.size(1);
    const std::int64_t voxels = s.numel() / std::max<std::int64_t>(1, b_count * classes);
    const std::int64_t blocks_per_scene = (voxels + kBlock - 1) / kBlock;
    torch::Tensor out = torch::empty(s.sizes(), s.options().dtype(torch::kBool));
    const float* in = s.data_ptr<float>();
    bool* mask = out.data_ptr<bool>();
    at::parallel_for(0, b_count * blocks_per_scene, 1, [&](std::int64_t first, std::int64_t last) {
        std::vector<std::uint8_t> rank(static_cast<std::size_t>(kBlock));
        for (std::int64_t blk = first; blk < last; ++blk) {
            const std::int64_t v0 = (blk % blocks_per_scene) * kBlock;
            const std::int64_t n_v = std::min(kBlock, voxels - v0);
            const std::int64_t base = (blk / blocks_per_scene) * classes * voxels + v0;
            for (std::int64_t c = 0; c < classes; ++c) {
                const float* sc = in + base + c * voxels;
                std::uint8_t* r = rank.data();
                std::fill(r, r + n_v, std::uint8_t{0});
                for (std::int64_t j = 0; j < classes; ++j) {
                    if (j == c) continue;
                    const float* sj = in + base + j * voxels;
                    if (j < c) {
                        for (std::int64_t v = 0; v < n_v; ++v)
                            r[v] = static_cast<std::uint8_t>(r[v] + (sj[v] >= sc[v] ? 1 : 0));
                    } else {
                        for (std::int64_t v = 0; v < n_v; ++v)
                            r[v] = static_cast<std::uint8_t>(r[v] + (sj[v] > sc[v] ? 1 : 0));
                    }
                }
                bool* m = mask + base + c * voxels;
                for (std::int64_t v = 0; v < n_v; ++v) m[v] = r[v] < k;
            }
        }
    });
    return out;
}

}  // namespace

torch::Tensor TopKMask(const torch::Tensor& scores, int k) {
    torch::NoGradGuard no_grad;
    const auto kk = std::min<std::int64_t>(k, scores.size(1));
    if (scores.device().is_cpu() && scores.scalar_type() == torch::kFloat)
        return TopKMaskCpu(scores, static_cast<int>(kk));
    const auto idx = std::get<1>(scores.topk(kk, 1));
    return torch::zeros(scores.sizes(), scores.options().dtype(torch::kBool))
        .scatter_(1, idx, true);
}

torch::Tensor CandidateMask(const torch::Tensor& teacher_probs, const torch::Tensor& similarity,
                            int k, const torch::Tensor& proto_valid) {
    torch::Tensor mask;
    if (teacher_probs.defined()) mask = TopKMask(teacher_probs, k);
    if (similarity.defined()) {
        torch::Tensor s = TopKMask(similarity, k);
        // Classes without a prototype rank below every cosine, so the top-K's valid members are
        // the top min(k, n_valid) valid classes; the rest of the K slots are dropped, not filled
        // with the lowest class ids (issue #28: {0..8} everywhere at the start of the robust
        // stage, when the bank held class 0 alone).
        if (proto_valid.defined()) {
            std::vector<std::int64_t> shape(static_cast<std::size_t>(s.dim()), 1);
            shape[0] = proto_valid.size(0);
            shape[1] = proto_valid.size(1);
            s = s & proto_valid.view(shape);
        }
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

NlForm ParseNlForm(const std::string& name) {
    if (name == "logsumexp") return NlForm::kLogSumExp;
    if (name == "clamp") return NlForm::kClamp;
    Fail("method.nl_form: expected logsumexp or clamp, got '", name, "'");
}

torch::Tensor LogOneMinusSoftmax(const torch::Tensor& logits, NlForm form) {
    if (form == NlForm::kClamp)
        return torch::log1p(-torch::softmax(logits, 1).clamp_max(1.0 - 1e-6));
    // e_j = exp(z_j - max z) (the shift is a constant of the log ratio, so it carries no
    // gradient); S = sum_j e_j. For c not the argmax, sum_{j != c} e_j = S - e_c >= 1 (it holds
    // the argmax's 1): no cancellation. For the argmax class S - e_c would lose everything below
    // float's epsilon, so its sum is taken over the other classes directly.
    const torch::Tensor shift = std::get<0>(logits.detach().max(1, true));
    const torch::Tensor e = torch::exp(logits - shift);
    const torch::Tensor total = e.sum(1, true);
    const torch::Tensor is_max = torch::zeros_like(e, e.options().dtype(torch::kBool))
                                     .scatter_(1, std::get<1>(logits.detach().max(1, true)), true);
    const torch::Tensor others = (e * (~is_max).to(e.scalar_type())).sum(1, true);
    const torch::Tensor rest = torch::where(is_max, others.expand_as(e), total - e);
    // The smallest normal float keeps the log finite where every other class underflowed.
    return torch::log(rest.clamp_min(std::numeric_limits<float>::min())) - torch::log(total);
}

torch::Tensor NegativeLabelLoss(const torch::Tensor& logits, const torch::Tensor& candidates,
                                const torch::Tensor& target, NlForm form) {
    const torch::Tensor out = (~candidates).to(logits.scalar_type());
    const torch::Tensor per_voxel =
        -(LogOneMinusSoftmax(logits, form) * out).sum(1) / out.sum(1).clamp_min(1);
    return EvaluatedMean(per_voxel, target);
}

}  // namespace occ::train::dpr
