#include "methods/dpr_occ/CandidateSets.hpp"

#include <ATen/Parallel.h>

#include <algorithm>
#include <cmath>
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

namespace {

// L_NL's log-sum-exp form on the CPU in float32, fused: the per-voxel loss and its gradient in
// z in one pass over a block of voxels (the tensor form costs a dozen [B, 20, X, Y, Z] temporaries
// and their backward: DPR-Occ's step went from 1.41x to 1.49x the base method's with it). Per
// voxel, a the argmax, e_c = exp(z_c - z_a), S = sum e, S_o = sum_{c != a} e (summed directly),
// rest_c = S - e_c (S_o for a), n = |NL|:
//   L = -(1/n) sum_{c in NL} [log rest_c - log S]
//   dL/dz_k = (1/n) ([k in NL] p_k - p_k sum_{c in NL, c != k} r_c),  r_c = e_c / rest_c,
// from d(-log(1 - p_c))/dz_k = r_c (delta_ck - p_k) and r_k (1 - p_k) = p_k. The sum without k
// is taken as R_o (over NL without a) adjusted by k's and a's own terms, so that a saturated a
// (r_a ~ 1e13) never enters a difference.
struct FusedNl {
    torch::Tensor loss;  ///< [B, V]
    torch::Tensor grad;  ///< [B, K, V]
};

FusedNl NegativeLabelCpu(const torch::Tensor& logits, const torch::Tensor& candidates) {
    constexpr std::int64_t kBlock = 256;
    const torch::Tensor z = logits.contiguous();
    const torch::Tensor pl = candidates.contiguous();
    const std::int64_t b_count = z.size(0), classes = z.size(1);
    const std::int64_t voxels = z.numel() / std::max<std::int64_t>(1, b_count * classes);
    const std::int64_t blocks_per_scene = (voxels + kBlock - 1) / kBlock;
    FusedNl out{torch::empty({b_count, voxels}, z.options()), torch::empty(z.sizes(), z.options())};
    const float* in = z.data_ptr<float>();
    const bool* cand = pl.data_ptr<bool>();
    float* loss = out.loss.data_ptr<float>();
    float* grad = out.grad.data_ptr<float>();
    constexpr float kTiny = std::numeric_limits<float>::min();
    at::parallel_for(0, b_count * blocks_per_scene, 1, [&](std::int64_t first, std::int64_t last) {
        // Per-voxel accumulators of the block, as raw pointers (indexed by the voxel).
        std::vector<float> store(8 * static_cast<std::size_t>(kBlock));
        float* m = store.data();
        float *sum = m + kBlock, *sum_o = sum + kBlock, *n = sum_o + kBlock;
        float *lsum = n + kBlock, *r_o = lsum + kBlock, *r_a = r_o + kBlock, *a_in = r_a + kBlock;
        std::vector<std::int64_t> arg_store(static_cast<std::size_t>(kBlock));
        std::int64_t* arg = arg_store.data();
        for (std::int64_t blk = first; blk < last; ++blk) {
            const std::int64_t scene = blk / blocks_per_scene;
            const std::int64_t v0 = (blk % blocks_per_scene) * kBlock;
            const std::int64_t n_v = std::min(kBlock, voxels - v0);
            const std::int64_t base = scene * classes * voxels + v0;
            const auto zc = [&](std::int64_t c) { return in + base + c * voxels; };
            const auto ec = [&](std::int64_t c) { return grad + base + c * voxels; };
            const auto nl = [&](std::int64_t c, std::int64_t v) {
                return !cand[base + c * voxels + v];
            };
            for (std::int64_t v = 0; v < n_v; ++v) m[v] = zc(0)[v], arg[v] = 0;
            for (std::int64_t c = 1; c < classes; ++c)
                for (std::int64_t v = 0; v < n_v; ++v) {
                    const bool up = zc(c)[v] > m[v];
                    m[v] = up ? zc(c)[v] : m[v];
                    arg[v] = up ? c : arg[v];
                }
            std::fill(sum, sum + n_v, 0.0f);
            std::fill(sum_o, sum_o + n_v, 0.0f);
            for (std::int64_t c = 0; c < classes; ++c)  // e_c, kept in the gradient's storage
                for (std::int64_t v = 0; v < n_v; ++v) {
                    const float e = std::exp(zc(c)[v] - m[v]);
                    ec(c)[v] = e;
                    sum[v] += e;
                    sum_o[v] += arg[v] == c ? 0.0f : e;
                }
            std::fill(n, n + n_v, 0.0f);
            std::fill(lsum, lsum + n_v, 0.0f);
            std::fill(r_o, r_o + n_v, 0.0f);
            for (std::int64_t c = 0; c < classes; ++c)
                for (std::int64_t v = 0; v < n_v; ++v) {
                    const bool is_a = arg[v] == c, out_c = nl(c, v);
                    const float rest = std::max(is_a ? sum_o[v] : sum[v] - ec(c)[v], kTiny);
                    const float r = ec(c)[v] / rest;
                    n[v] += out_c ? 1.0f : 0.0f;
                    lsum[v] += out_c ? std::log(rest) : 0.0f;
                    r_o[v] += (out_c && !is_a) ? r : 0.0f;
                    if (is_a) r_a[v] = r, a_in[v] = out_c ? 1.0f : 0.0f;
                }
            for (std::int64_t v = 0; v < n_v; ++v)
                loss[scene * voxels + v0 + v] =
                    n[v] > 0 ? -(lsum[v] - n[v] * std::log(sum[v])) / n[v] : 0.0f;
            for (std::int64_t c = 0; c < classes; ++c)
                for (std::int64_t v = 0; v < n_v; ++v) {
                    const bool is_a = arg[v] == c, out_c = nl(c, v);
                    const float e = ec(c)[v], p = e / sum[v];
                    const float r = is_a ? 0.0f : e / std::max(sum[v] - e, kTiny);
                    const float others =
                        is_a ? r_o[v] : r_o[v] - (out_c ? r : 0.0f) + a_in[v] * r_a[v];
                    const float g = (out_c ? p : 0.0f) - p * others;
                    ec(c)[v] = n[v] > 0 ? g / n[v] : 0.0f;
                }
        }
    });
    return out;
}

class FusedNegativeLabel : public torch::autograd::Function<FusedNegativeLabel> {
  public:
    static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& logits,
                                 const torch::Tensor& candidates) {
        FusedNl r = NegativeLabelCpu(logits, candidates);
        ctx->save_for_backward({r.grad});
        std::vector<std::int64_t> shape = logits.sizes().vec();
        shape.erase(shape.begin() + 1);
        return r.loss.view(shape);
    }
    static torch::autograd::tensor_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::tensor_list grad_out) {
        const torch::Tensor g = ctx->get_saved_variables()[0];
        return {g * grad_out[0].unsqueeze(1), torch::Tensor()};
    }
};

}  // namespace

torch::Tensor NegativeLabelPerVoxel(const torch::Tensor& logits, const torch::Tensor& candidates,
                                    NlForm form) {
    if (form == NlForm::kLogSumExp && logits.device().is_cpu() &&
        logits.scalar_type() == torch::kFloat && candidates.scalar_type() == torch::kBool)
        return FusedNegativeLabel::apply(logits, candidates);
    const torch::Tensor out = (~candidates).to(logits.scalar_type());
    return -(LogOneMinusSoftmax(logits, form) * out).sum(1) / out.sum(1).clamp_min(1);
}

torch::Tensor NegativeLabelLoss(const torch::Tensor& logits, const torch::Tensor& candidates,
                                const torch::Tensor& target, NlForm form) {
    return EvaluatedMean(NegativeLabelPerVoxel(logits, candidates, form), target);
}

}  // namespace occ::train::dpr
