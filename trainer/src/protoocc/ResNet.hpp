#pragma once

// The image backbone of ProtoOcc's ResNet variant (shared/spec/protoocc.md): torchvision's ResNet
// (v1.5: the stride in the bottleneck's 3x3 convolution), its parameter names, so that
// torchvision's weights load by name. The classifier (avgpool, fc) is left out: the backbone
// returns its stages' feature maps.
#include <torch/torch.h>

#include <filesystem>
#include <string>
#include <vector>

namespace occ::train {

/// Which ResNet: "resnet18" / "resnet34" (BasicBlock) or "resnet50" / "resnet101" (Bottleneck),
/// with torchvision's stage depths. `width` is the stem's channels (64 in torchvision), a key for
/// the small CPU presets; stage s has width * 2^s (x 4 for bottlenecks) output channels.
struct ResNetOptions {
    std::string depth = "resnet50";
    std::int64_t width = 64;
};

/// torchvision's (and mmdet's) residual blocks, with their parameter names: BasicBlock (conv1,
/// bn1, conv2, bn2) or Bottleneck (+ conv3, bn3; stride on conv2), and downsample.0 / .1 (1x1
/// convolution and BatchNorm) when the stride or the width changes.
class ResNetBlockImpl : public torch::nn::Module {
  public:
    ResNetBlockImpl(std::int64_t in, std::int64_t planes, std::int64_t stride, bool bottleneck);
    torch::Tensor forward(const torch::Tensor& x);

  private:
    bool bottleneck_;
    torch::nn::Conv2d conv1_{nullptr}, conv2_{nullptr}, conv3_{nullptr};
    torch::nn::BatchNorm2d bn1_{nullptr}, bn2_{nullptr}, bn3_{nullptr};
    torch::nn::Sequential downsample_{nullptr};
};
TORCH_MODULE(ResNetBlock);

class ResNetImpl : public torch::nn::Module {
  public:
    explicit ResNetImpl(const ResNetOptions& options);
    /// The outputs of layer1 .. layer4 for an image batch [B, 3, H, W] (strides 4, 8, 16, 32).
    std::vector<torch::Tensor> forward(const torch::Tensor& images);
    /// Output channels of layer1 .. layer4.
    const std::vector<std::int64_t>& StageChannels() const { return channels_; }

  private:
    torch::nn::Conv2d conv1_{nullptr};
    torch::nn::BatchNorm2d bn1_{nullptr};
    std::vector<torch::nn::Sequential> layers_;
    std::vector<std::int64_t> channels_;
};
TORCH_MODULE(ResNet);

/// Loads a plain dict {name: tensor} saved with torch.save (scripts/export_resnet50.py) into
/// `module`'s parameters and buffers. Every name of the module must be in the file with its shape,
/// and the file may hold nothing else but `fc.*` (torchvision's classifier, dropped): otherwise an
/// occ::Error naming the file and the first names that differ. Returns the file's SHA-256 (for
/// the run's log).
std::string LoadStateDict(torch::nn::Module& module, const std::filesystem::path& file);

}  // namespace occ::train
