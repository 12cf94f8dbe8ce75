#pragma once

// DPR-Occ's dual-source candidate sets and the losses on them (paper Eqs. union fusion, L_PLL,
// L_NL). Tensors have classes on dim 1: [B, K, ...].
#include <torch/torch.h>

namespace occ::train::dpr {

/// The classes among the top `k` of `scores` (dim 1) as a bool mask. On the CPU in float32 a
/// selection loop (ties keep the lower class); elsewhere torch::topk.
torch::Tensor TopKMask(const torch::Tensor& scores, int k);

/// PL_v = TopK(teacher probabilities, k) union TopK(S(v, .), k); either source may be undefined
/// (the `pred` / `proto` evidence ablations). NL_v is its complement.
torch::Tensor CandidateMask(const torch::Tensor& teacher_probs, const torch::Tensor& similarity,
                            int k);

/// L_PLL = -mean_v (1 / |PL_v|) sum_{c in PL_v} log p_stu(c), the mean over evaluated voxels
/// (target != 255).
torch::Tensor PartialLabelLoss(const torch::Tensor& logits, const torch::Tensor& candidates,
                               const torch::Tensor& target);

/// L_NL = -mean_v (1 / |NL_v|) sum_{c in NL_v} log(1 - p_stu(c)), NL_v = not PL_v, the mean over
/// evaluated voxels; a voxel whose NL_v is empty contributes 0. p is clamped below 1 - 1e-6 so the
/// log stays finite.
torch::Tensor NegativeLabelLoss(const torch::Tensor& logits, const torch::Tensor& candidates,
                                const torch::Tensor& target);

}  // namespace occ::train::dpr
