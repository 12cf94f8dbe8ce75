#pragma once

// ProtoOcc's dual-branch encoder (shared/spec/protoocc.md; the released Dual_Branch_Encoder with
// its SemanticKITTI settings): a 3-D voxel branch and a BEV branch (height folded into channels,
// BasicBlock + ConvNeXt-v2 stages, an LSS FPN) fused at every scale. Parameter names follow the
// released modules.
#include <torch/torch.h>

namespace occ::train {

/// Widths (the released SemanticKITTI ones are the defaults: 80 in, 80 out, Z = 16). The voxel
/// branch uses out/2, 4 out and 8 out channels; the BEV branch 2 in, 4 in and 8 in.
struct DualBranchOptions {
    std::int64_t in_channels = 80;   ///< numC_Trans: the view transform's context channels
    std::int64_t out_channels = 80;  ///< voxel_out_channels
    std::int64_t z = 16;             ///< grid height; x and y multiples of 8, z of 4
    int convnext_blocks = 2;         ///< per BEV stage
    std::int64_t convnext_kernel = 7;
};

/// ConvNeXt-v2 block as released: depthwise k x k conv, LayerNorm (eps 1e-6, channels last),
/// Linear to 4 dim, GELU, GRN, Linear back, residual. The GRN's norm is sqrt(sum x^2 + 1e-6) over
/// the plane (the 1e-6 inside the root is the released code's), divided by its channel mean + 1e-6.
class ConvNextBlockImpl : public torch::nn::Module {
  public:
    ConvNextBlockImpl(std::int64_t dim, std::int64_t kernel);
    torch::Tensor forward(const torch::Tensor& x);

  private:
    torch::nn::Conv2d dwconv_{nullptr};
    torch::nn::LayerNorm norm_{nullptr};
    torch::nn::Linear pwconv1_{nullptr}, pwconv2_{nullptr};
    torch::Tensor gamma_, beta_;
};
TORCH_MODULE(ConvNextBlock);

class DualBranchEncoderImpl : public torch::nn::Module {
  public:
    explicit DualBranchEncoderImpl(const DualBranchOptions& options);
    /// [B, in, X, Y, Z] (the splat's layout) -> [B, out, X, Y, Z].
    torch::Tensor forward(const torch::Tensor& voxels);

  private:
    std::vector<torch::Tensor> Bev(const torch::Tensor& folded);
    torch::Tensor BevNeck(const std::vector<torch::Tensor>& bev);

    DualBranchOptions o_;
    torch::nn::Conv2d fold_{nullptr};
    std::vector<torch::nn::Sequential> bev_stages_;
    torch::nn::Sequential vox_first_{nullptr}, vox1_{nullptr}, vox2_{nullptr}, vox3_{nullptr},
        vox4_{nullptr}, up2_{nullptr}, up3_{nullptr}, up_final_{nullptr}, bev_ch1_{nullptr},
        bev_ch2_{nullptr}, bev_ch3_{nullptr}, cat_conv1_{nullptr}, cat_conv2_{nullptr},
        neck_up2_{nullptr}, voxelize_{nullptr};
};
TORCH_MODULE(DualBranchEncoder);

}  // namespace occ::train
