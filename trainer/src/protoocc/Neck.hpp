#pragma once

// The image neck of ProtoOcc's ResNet variant (shared/spec/protoocc.md: "FPN 1024/2048 -> 512"):
// mmdet's FPN over the last two ResNet stages with only its finest output kept (BEVDet's
// CustomFPN, out_ids [0]): a 1x1 lateral convolution per stage (with bias, no norm or
// activation), the coarser one upsampled x2 by nearest neighbour and added, then one 3x3
// convolution. Output: `out_channels` at stride 16.
#include <torch/torch.h>

namespace occ::train {

class ImageNeckImpl : public torch::nn::Module {
  public:
    ImageNeckImpl(std::int64_t stride16_channels, std::int64_t stride32_channels,
                  std::int64_t out_channels);
    /// `c4` [B, stride16_channels, h, w] and `c5` [B, stride32_channels, h / 2, w / 2] (h, w even)
    /// -> [B, out_channels, h, w].
    torch::Tensor forward(const torch::Tensor& c4, const torch::Tensor& c5);

  private:
    torch::nn::Conv2d lateral4_{nullptr}, lateral5_{nullptr}, fpn4_{nullptr};
};
TORCH_MODULE(ImageNeck);

}  // namespace occ::train
