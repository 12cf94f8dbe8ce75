#pragma once

// ProtoOcc's voxel head and its losses (shared/spec/protoocc.md; the released `cnn3d_decoder`
// with its SemanticKITTI settings).
#include <torch/torch.h>

namespace occ::train {

/// Conv3d in -> features (3^3, bias) + ReLU, then per voxel Linear(features, 2 features),
/// Softplus, Linear(2 features, classes). Input [B, in, X, Y, Z]; `forward` returns the logits
/// [B, classes, X, Y, Z] and the features [B, features, X, Y, Z] (after the ReLU: what DPR-Occ and
/// the query decoder take).
class VoxelHeadImpl : public torch::nn::Module {
  public:
    VoxelHeadImpl(std::int64_t in_channels, std::int64_t features = 32, std::int64_t classes = 20);
    std::pair<torch::Tensor, torch::Tensor> forward(const torch::Tensor& voxels);

  private:
    torch::nn::Conv3d conv_{nullptr};
    torch::nn::Linear hidden_{nullptr}, classifier_{nullptr};
};
TORCH_MODULE(VoxelHead);

/// Lovasz-softmax (Berman et al. 2018) over the voxels with a label other than `ignore`, the
/// classes present in them, averaged; 0 when no voxel is labelled. probs [B, C, X, Y, Z] (softmax
/// probabilities), labels [B, X, Y, Z] int64.
torch::Tensor LovaszSoftmax(const torch::Tensor& probs, const torch::Tensor& labels,
                            std::int64_t ignore = 255);

/// The scene-class affinity terms as ProtoOcc releases them (they differ from MonoScene's): each
/// ratio x (precision, recall, specificity) becomes the term -log(x'), x' = x moved into
/// [1e-5, 1 - 1e-5) by one step of 1e-5 (its `inverse_sigmoid` then BCE-with-logits against 1),
/// with 1e-5 added to every denominator. Geo: empty (class 0) against occupied. Sem: the mean over
/// the classes 0 .. C-2 present among the labelled voxels (the released loop stops before the
/// last class, 19 traffic-sign, which never contributes); precision only where the class's
/// probabilities sum above 0, specificity only where some labelled voxel is of another class.
torch::Tensor GeoScalProtoOcc(const torch::Tensor& logits, const torch::Tensor& labels);
torch::Tensor SemScalProtoOcc(const torch::Tensor& logits, const torch::Tensor& labels);

}  // namespace occ::train
