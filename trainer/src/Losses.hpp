#pragma once

// The SSC losses (shared/spec/losses.md). Every loss takes logits [B, K, ...] and integer targets
// [B, ...] (train ids, 255 ignored) and returns a scalar; they share one interface so that the
// robust methods replace the cross-entropy terms without touching the training loop.
#include <torch/torch.h>

#include <array>
#include <memory>
#include <string>
#include <vector>

namespace occ::train {

inline constexpr std::int64_t kIgnoreIndex = 255;

/// A per-voxel semantic loss term (the "CE terms" of L_base, replaceable by the methods).
class SemanticLoss {
  public:
    virtual ~SemanticLoss() = default;
    virtual torch::Tensor operator()(const torch::Tensor& logits,
                                     const torch::Tensor& target) const = 0;
    virtual std::string Name() const = 0;
};

/// Class-weighted cross-entropy, ignore 255: sum_i w_{y_i} l_i / sum_i w_{y_i} (an undefined weight
/// tensor means unweighted).
class WeightedCrossEntropy : public SemanticLoss {
  public:
    explicit WeightedCrossEntropy(torch::Tensor weights = {}) : weights_(std::move(weights)) {}
    torch::Tensor operator()(const torch::Tensor& logits,
                             const torch::Tensor& target) const override;
    std::string Name() const override { return "ce"; }

  private:
    torch::Tensor weights_;
};

/// MonoScene's geometry scene-class affinity loss (empty vs occupied) on the voxels with y != 255.
torch::Tensor GeoScalLoss(const torch::Tensor& logits, const torch::Tensor& target);
/// MonoScene's semantic scene-class affinity loss: mean over the classes present in the batch.
torch::Tensor SemScalLoss(const torch::Tensor& logits, const torch::Tensor& target);

/// LMSCNet's class weights w_c = 1 / ln(count_c + 0.001) from per-class voxel counts (train ids
/// 0..19). A class with no voxel gets weight 0 (it never is a target).
torch::Tensor ClassWeights(const std::array<std::int64_t, 20>& counts);

/// L_base: the semantic term at full scale (and on the multi-scale heads' targets, when given),
/// plus optional sem_scal / geo_scal on the full-scale output.
struct BaseLoss {
    std::shared_ptr<SemanticLoss> semantic;
    bool sem_scal = false;
    bool geo_scal = false;
    torch::Tensor operator()(const torch::Tensor& logits, const torch::Tensor& target,
                             const std::vector<torch::Tensor>& aux_logits = {},
                             const std::vector<torch::Tensor>& aux_targets = {}) const;
};

}  // namespace occ::train
