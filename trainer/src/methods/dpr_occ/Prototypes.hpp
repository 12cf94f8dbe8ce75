#pragma once

// DPR-Occ's class prototypes (paper IV-A, after ProtoOcc): scene-adaptive prototypes are class
// means of the EMA teacher's voxel features over the voxels the teacher assigns to the class;
// the scene-agnostic bank is their moving average across training steps.
#include <torch/torch.h>

#include <functional>
#include <string>

namespace occ::train::dpr {

/// Class means of one batch, per scene and over the whole batch.
struct ScenePrototypes {
    torch::Tensor scene;          ///< [B, K, F] mean feature per scene and class (0 if absent)
    torch::Tensor scene_present;  ///< [B, K] bool: the class has an assigned voxel in the scene
    torch::Tensor batch;          ///< [K, F] mean over the batch's assigned voxels
    torch::Tensor batch_present;  ///< [K] bool
    torch::Tensor batch_sum;      ///< [K, F] the sum behind `batch`
    torch::Tensor batch_count;    ///< [K] its voxels
    torch::Tensor argmax;         ///< [B, V] the teacher's class of every voxel
};

/// For probabilities [B, K, V]: the top-1 minus top-2 probability and the argmax class, [B, V]
/// each (ties keep the lower class).
std::pair<torch::Tensor, torch::Tensor> TopTwoMargin(const torch::Tensor& probs);

/// Which voxels define a class's mean: the teacher's argmax class of every voxel (`argmax`), or
/// only voxels whose top-1 minus top-2 probability exceeds `margin` (`margin`, ProtoOcc's rule).
/// Every voxel of the scene counts (ProtoOcc uses no ignore mask: features of unobserved voxels
/// are still the teacher's view of the scene). `features` [B, F, ...], `probs` [B, K, ...].
ScenePrototypes ComputeScenePrototypes(const torch::Tensor& features, const torch::Tensor& probs,
                                       const std::string& assign, double margin);

/// Makes `p.batch` the mean over every rank's batch (a multi-process run): the sums and counts
/// are summed by `all_reduce_sum`, so that every rank's bank sees the same update.
void ReduceBatchPrototypes(ScenePrototypes& p,
                           const std::function<void(torch::Tensor&)>& all_reduce_sum);

/// The scene-agnostic bank: bank_c <- (1 - m) bank_c + m adaptive_c for the classes present in a
/// batch, a class's first adaptive prototype initialising it (ProtoOcc's update, m = 0.01).
class PrototypeBank {
  public:
    PrototypeBank() = default;
    PrototypeBank(std::int64_t classes, std::int64_t dims, double momentum,
                  const torch::Device& device);
    void Update(const ScenePrototypes& p);
    /// The fused prototype of every scene and class: (1 - mix) scene + mix bank where the class is
    /// in the scene and the bank has it, the scene's alone where the bank lacks it, the bank's
    /// where the scene lacks the class; `valid` [B, K] is false where neither has it.
    std::pair<torch::Tensor, torch::Tensor> Fuse(const ScenePrototypes& p, double mix) const;
    const torch::Tensor& Table() const { return table_; }
    const torch::Tensor& Initialised() const { return initialised_; }
    void Save(torch::serialize::OutputArchive& archive) const;
    void Load(torch::serialize::InputArchive& archive, const torch::Device& device);

  private:
    torch::Tensor table_;        ///< [K, F]
    torch::Tensor initialised_;  ///< [K] bool
    double momentum_ = 0.01;
};

/// S(v, c) = cos(f_v, p_c) (paper Eq. similarity) for every voxel and class: features [B, F, ...]
/// and prototypes [B, K, F] give [B, K, ...]; classes without a valid prototype get -2, below any
/// cosine, so that they are chosen last.
torch::Tensor CosineSimilarity(const torch::Tensor& features, const torch::Tensor& prototypes,
                               const torch::Tensor& valid);

}  // namespace occ::train::dpr
