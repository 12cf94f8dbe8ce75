#pragma once

// DPR-Occ's dual-source candidate sets and the losses on them (paper Eqs. union fusion, L_PLL,
// L_NL). Tensors have classes on dim 1: [B, K, ...].
#include <torch/torch.h>

#include <string>

namespace occ::train::dpr {

/// The classes among the top `k` of `scores` (dim 1) as a bool mask. On the CPU in float32 a
/// selection loop (ties keep the lower class); elsewhere torch::topk.
torch::Tensor TopKMask(const torch::Tensor& scores, int k);

/// PL_v = TopK(teacher probabilities, k) union TopK(S(v, .), k); either source may be undefined
/// (the `pred` / `proto` evidence ablations). NL_v is its complement. `proto_valid` [B, K] bool
/// (optional): the classes that have a prototype in each scene; the similarity's top-K is then
/// taken among them alone, so that a scene with n < k such classes adds those n.
torch::Tensor CandidateMask(const torch::Tensor& teacher_probs, const torch::Tensor& similarity,
                            int k, const torch::Tensor& proto_valid = {});

/// L_PLL = -mean_v (1 / |PL_v|) sum_{c in PL_v} log p_stu(c), the mean over evaluated voxels
/// (target != 255).
torch::Tensor PartialLabelLoss(const torch::Tensor& logits, const torch::Tensor& candidates,
                               const torch::Tensor& target);

/// How L_NL computes log(1 - p_c).
enum class NlForm {
    kLogSumExp,  ///< log sum_{j != c} e^{z_j} - log sum_j e^{z_j}: finite, and its gradient -p_c
                 ///< in z_c does not vanish when p_c saturates
    kClamp,      ///< log1p(-min(p_c, 1 - 1e-6)): no gradient at all once p_c > 1 - 1e-6
};
NlForm ParseNlForm(const std::string& name);

/// log(1 - softmax(z)_c) for every class (dim 1), in the given form.
torch::Tensor LogOneMinusSoftmax(const torch::Tensor& logits, NlForm form);

/// -(1 / |NL_v|) sum_{c in NL_v} log(1 - p_stu(c)) per voxel ([B, ...]; 0 where NL_v is empty).
/// The log-sum-exp form on CPU float32 is one fused kernel with its own backward; elsewhere
/// (and for `clamp`) tensor operations.
torch::Tensor NegativeLabelPerVoxel(const torch::Tensor& logits, const torch::Tensor& candidates,
                                    NlForm form);

/// L_NL = -mean_v (1 / |NL_v|) sum_{c in NL_v} log(1 - p_stu(c)), NL_v = not PL_v, the mean over
/// evaluated voxels; a voxel whose NL_v is empty contributes 0.
torch::Tensor NegativeLabelLoss(const torch::Tensor& logits, const torch::Tensor& candidates,
                                const torch::Tensor& target, NlForm form = NlForm::kLogSumExp);

}  // namespace occ::train::dpr
