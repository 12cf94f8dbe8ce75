#pragma once

// ProtoOcc's camera-aware depth net (BEVDepth's DepthNet as the released SemanticKITTI view
// transformer builds it; shared/spec/protoocc.md). Parameter names follow the released modules so
// that its weights map by name; the deformable convolution (depth_conv.4) is left out, as the
// nuScenes config does (use_dcn False): depth_conv.5 follows the ASPP directly.
#include <torch/torch.h>

#include "protoocc/ResNet.hpp"

namespace occ::train {

/// The 33 camera numbers of a batch (BEVDepth's get_mlp_input for a 3x4 intrinsic and a 4x4 BDA),
/// [B, 33]: P2's fx, fy, cx, cy and its 4th column; post_rot's first two rows with post_tran's x
/// and y; the BDA's [0,0], [0,1], [1,0], [1,1], [2,2] and its translation; then the camera ->
/// velodyne transform inv(Tr) as its 3x4 rows. Inputs as CameraBatch holds them.
torch::Tensor CameraMlpInput(const torch::Tensor& p2, const torch::Tensor& lidar2cam,
                             const torch::Tensor& post_rot, const torch::Tensor& post_tran,
                             const torch::Tensor& bda);

/// ASPP (DeepLab v3): 1x1 and three 3x3 atrous branches (dilations 6, 12, 18) and the image
/// pooling branch, each convolution without bias + BatchNorm + ReLU, concatenated, 1x1, BN, ReLU,
/// dropout 0.5.
class AsppImpl : public torch::nn::Module {
  public:
    AsppImpl(std::int64_t in, std::int64_t mid);
    torch::Tensor forward(const torch::Tensor& x);

  private:
    std::vector<torch::nn::Sequential> branches_;
    torch::nn::Sequential pool_{nullptr};
    torch::nn::Conv2d conv1_{nullptr};
    torch::nn::BatchNorm2d bn1_{nullptr};
    torch::nn::Dropout dropout_{nullptr};
};
TORCH_MODULE(Aspp);

/// reduce_conv (3x3 + BN + ReLU) of the image features; the camera numbers through BatchNorm1d
/// and two MLPs into squeeze-excitation gates (one for depth, one for context); context: 1x1 to
/// `context` channels; depth: 3 BasicBlocks, ASPP, 1x1 to `depth_bins` logits. `forward` returns
/// [B, depth_bins + context, h, w] (logits first, as released).
class DepthNetImpl : public torch::nn::Module {
  public:
    DepthNetImpl(std::int64_t in, std::int64_t mid, std::int64_t context, std::int64_t depth_bins,
                 std::int64_t cam_channels = 33);
    torch::Tensor forward(const torch::Tensor& features, const torch::Tensor& mlp_input);

  private:
    struct Gate {
        torch::nn::Linear fc1{nullptr}, fc2{nullptr};
        torch::nn::Conv2d reduce{nullptr}, expand{nullptr};
    };
    Gate MakeGate(const std::string& mlp, const std::string& se, std::int64_t cam,
                  std::int64_t mid);
    static torch::Tensor Apply(Gate g, const torch::Tensor& x, const torch::Tensor& cam);

    torch::nn::Sequential reduce_conv_{nullptr};
    torch::nn::Conv2d context_conv_{nullptr};
    torch::nn::BatchNorm1d bn_{nullptr};
    Gate depth_gate_, context_gate_;
    std::vector<ResNetBlock> blocks_;
    Aspp aspp_{nullptr};
    torch::nn::Conv2d depth_out_{nullptr};
};
TORCH_MODULE(DepthNet);

/// The depth supervision (weight 1 in ProtoOcc): binary cross-entropy of the depth probabilities
/// `probs` [B, D, h, w] against the one-hot LiDAR bins `targets` [B, h, w] (camera::DepthTargets:
/// a bin, or -1 where the patch has none), summed over the patches with a bin and the D bins, over
/// max(1, their number). Each log clamped at -100, as torch's binary_cross_entropy.
torch::Tensor DepthBceLoss(const torch::Tensor& probs, const torch::Tensor& targets);

}  // namespace occ::train
