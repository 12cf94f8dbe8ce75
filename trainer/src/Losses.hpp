#pragma once

// The SSC losses and the robust per-voxel terms (shared/spec/losses.md). Logits are [B, K, ...]
// (classes on dim 1, any spatial shape) and targets [B, ...] train ids with 255 ignored. Per-voxel
// terms return [B, ...] values computed at every voxel (ignored ones with a stand-in label), and
// are reduced by `WeightedMean` over the evaluated voxels only: no boolean indexing, so no host
// synchronisation inside a loss. Every function works in the logits' dtype (float32 in training,
// float64 in the gradient tests).
#include <torch/torch.h>

#include <array>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace occ::train {

inline constexpr std::int64_t kIgnoreIndex = 255;

/// The target with ignored voxels replaced by class 0 (so gathers stay in range).
torch::Tensor SafeTarget(const torch::Tensor& target);
/// 1 on evaluated voxels (target != 255), 0 elsewhere, in `dtype`.
torch::Tensor EvaluatedMask(const torch::Tensor& target, torch::ScalarType dtype);

/// sum_i w_{y_i} l_i / sum_i w_{y_i} over the evaluated voxels (CrossEntropyLoss(weight=w)'s
/// reduction); plain mean when `weights` is undefined; 0 when no voxel is evaluated.
torch::Tensor WeightedMean(const torch::Tensor& per_voxel, const torch::Tensor& target,
                           const torch::Tensor& weights);

// Per-voxel terms: z [B, K, ...] logits, y [B, ...] safe labels (no 255), result [B, ...].
/// -log p_y.
torch::Tensor VoxelCe(const torch::Tensor& z, const torch::Tensor& y);
/// NCE = (-log p_y) / (-sum_k log p_k).
torch::Tensor VoxelNce(const torch::Tensor& z, const torch::Tensor& y);
/// AGCE = [(a + 1)^q - (a + p_y)^q] / q (p_y unclamped, as the released code).
torch::Tensor VoxelAgce(const torch::Tensor& z, const torch::Tensor& y, double a, double q);
/// NNCE = 1 - t_y / sum_k t_k, t_k = -log(min_prob) + log clamp(p_k, min_prob, 1).
torch::Tensor VoxelNnce(const torch::Tensor& z, const torch::Tensor& y, double min_prob);
/// AMSE = (1/K) sum_k (p_k - a [k = y])^2 = (sum_k p_k^2 - 2 a p_y + a^2) / K.
torch::Tensor VoxelAmse(const torch::Tensor& z, const torch::Tensor& y, double a);
/// VCE = -log(a + p_y): the variation-bounded CE, variation ratio (1 + a) / a.
torch::Tensor VoxelVce(const torch::Tensor& z, const torch::Tensor& y, double a);
/// Not-true distillation: tau^2 KL(softmax(z~_T / tau) || softmax(z~_S / tau)), the logits of
/// class y removed from both (FedNTD's form). `teacher` carries no gradient.
torch::Tensor VoxelNtd(const torch::Tensor& student, const torch::Tensor& teacher,
                       const torch::Tensor& y, double tau);

/// A semantic loss on one head (the "CE terms" of L_base, which the methods replace).
class SemanticLoss {
  public:
    virtual ~SemanticLoss() = default;
    virtual torch::Tensor operator()(const torch::Tensor& logits,
                                     const torch::Tensor& target) const = 0;
    virtual std::string Name() const = 0;
    /// The loss's per-element term, z [N, K, ...] logits and y [N, ...] labels without 255, result
    /// [N, ...], for heads that weight and reduce it their own way (ProtoOcc's query class loss,
    /// 21 classes with the no-object). A loss without one cannot train those heads: occ::Error.
    virtual torch::Tensor Term(const torch::Tensor& z, const torch::Tensor& y) const;
};

/// Class-weighted cross-entropy, ignore 255: sum_i w_{y_i} l_i / sum_i w_{y_i} (an undefined weight
/// tensor means unweighted).
class WeightedCrossEntropy : public SemanticLoss {
  public:
    explicit WeightedCrossEntropy(torch::Tensor weights = {}) : weights_(std::move(weights)) {}
    torch::Tensor operator()(const torch::Tensor& logits,
                             const torch::Tensor& target) const override;
    std::string Name() const override { return "ce"; }
    torch::Tensor Term(const torch::Tensor& z, const torch::Tensor& y) const override {
        return VoxelCe(z, y);
    }

  private:
    torch::Tensor weights_;
};

/// A per-voxel term reduced by WeightedMean (the robust baselines' semantic losses).
class VoxelTermLoss : public SemanticLoss {
  public:
    using PerElement = std::function<torch::Tensor(const torch::Tensor& z, const torch::Tensor& y)>;
    VoxelTermLoss(std::string name, PerElement term, torch::Tensor weights)
        : name_(std::move(name)), term_(std::move(term)), weights_(std::move(weights)) {}
    torch::Tensor operator()(const torch::Tensor& logits,
                             const torch::Tensor& target) const override;
    std::string Name() const override { return name_; }
    torch::Tensor Term(const torch::Tensor& z, const torch::Tensor& y) const override {
        return term_(z, y);
    }

  private:
    std::string name_;
    PerElement term_;
    torch::Tensor weights_;
};

/// MonoScene's geometry scene-class affinity loss (empty vs occupied) on the voxels with y != 255;
/// each -log term clamped at 100 as MonoScene's binary_cross_entropy, empty denominators skipped.
torch::Tensor GeoScalLoss(const torch::Tensor& logits, const torch::Tensor& target);
/// MonoScene's semantic scene-class affinity loss: mean over the classes present in the batch.
torch::Tensor SemScalLoss(const torch::Tensor& logits, const torch::Tensor& target);

/// LMSCNet's class weights w_c = 1 / ln(count_c + 0.001) from per-class voxel counts (train ids
/// 0..19). A class with no voxel gets weight 0 (it never is a target).
torch::Tensor ClassWeights(const std::array<std::int64_t, 20>& counts);

/// L_base: the semantic term averaged over the heads (full scale, and the multi-scale heads when
/// given, as LMSCNet's compute_loss) times `semantic_weight`, plus optional sem_scal / geo_scal
/// (weight 1) on the full-scale output.
struct BaseLoss {
    std::shared_ptr<SemanticLoss> semantic;
    bool sem_scal = false;
    bool geo_scal = false;
    double semantic_weight = 1.0;  ///< loss.ce_weight (ProtoOcc's voxel CE: 10)
    torch::Tensor operator()(const torch::Tensor& logits, const torch::Tensor& target,
                             const std::vector<torch::Tensor>& aux_logits = {},
                             const std::vector<torch::Tensor>& aux_targets = {}) const;
};

}  // namespace occ::train
