#pragma once

// SSC backbones. A backbone maps a batch of input occupancy grids to per-voxel logits and
// features; the training loop and the methods only see this interface, so another backbone is
// one more class here.
#include <torch/torch.h>

#include <memory>
#include <string>
#include <vector>

namespace occ::train {

/// What a backbone returns for a batch.
struct SscOutput {
    torch::Tensor logits;    ///< [B, 20, X, Y, Z] at full (training) resolution
    torch::Tensor features;  ///< [B, F, X, Y, Z] per-voxel features (for the prototype methods)
    std::vector<torch::Tensor>
        aux_logits;  ///< multi-scale heads: [B, 20, X/s, Y/s, Z/s], s = 2, 4, 8
};

/// The interface of every SSC backbone.
class SscBackbone : public torch::nn::Module {
  public:
    /// `input`: [B, Z, X, Y] float occupancy (height as channels, as LMSCNet takes it).
    virtual SscOutput Forward(const torch::Tensor& input) = 0;
    /// A fresh copy with the same parameters and buffers (the EMA teacher), on `device`.
    virtual std::shared_ptr<SscBackbone> Copy(const torch::Device& device) const = 0;
    virtual std::string Name() const = 0;
    /// Channels of `SscOutput::features`.
    virtual std::int64_t FeatureDims() const = 0;
};

/// LMSCNet (Roldao et al., 3DV 2020): a 2D U-Net over the bird's-eye view with height as channels
/// (encoder Z, 1.5Z, 2Z, 2.5Z channels; for Z = 32: 32-48-64-80) and 3D ASPP-like segmentation
/// heads (Conv3d 1->8, dilated residual branches d = 1, 2, 3 with BatchNorm, Conv3d 8->20). With
/// `multi_scale`, heads at 1/2, 1/4 and 1/8 too. `head_width` replaces the heads' 8 channels;
/// features: the full-scale head's `head_width` channels before its classifier. Grid dims must be
/// multiples of 8 in x and y. Initialised as LMSCNet's weights_init.
std::shared_ptr<SscBackbone> MakeLmscnet(int height, int num_classes, bool multi_scale,
                                         int head_width = 8);

/// Which kernel runs the heads' 3-D convolutions on the CPU (float32).
/// - kOneDnn (the default): oneDNN (at::mkldnn_convolution, differentiable) at every grid size.
///   LibTorch 1.13 picks oneDNN for a batch-1 3-D convolution only when batch x channels x the
///   input's two leading spatial sizes exceed 20480; below that (the 1->8 stem at any grid, every
///   head at 128 x 128 x 16 and below) it falls back to slow_conv3d / slow_conv_dilated3d.
/// - kNative: LibTorch's own choice (what PyTorch does).
/// The two agree to float rounding (about 1e-7 relative); other devices always take kNative.
enum class Conv3dKernel { kOneDnn, kNative };
void SetConv3dKernel(Conv3dKernel kernel);
Conv3dKernel GetConv3dKernel();
/// "onednn" / "native"; throws occ::Error on anything else.
Conv3dKernel ParseConv3dKernel(const std::string& name);

/// How the EMA teacher's buffers (BatchNorm's running statistics) follow the student.
enum class EmaBuffers {
    kCopy,     ///< the student's buffers, every update (the teacher's statistics are current)
    kAverage,  ///< averaged with the parameters' momentum, as timm's ModelEmaV2 (before 0.9)
};
/// "copy" / "average"; throws occ::Error on anything else.
EmaBuffers ParseEmaBuffers(const std::string& name);

/// The EMA teacher's update: ema = d * ema + (1 - d) * model for the parameters; the
/// floating-point buffers are copied from the model or averaged the same way (`buffers`);
/// integer buffers (BatchNorm's step counters) are copied.
void UpdateEma(SscBackbone& ema, const SscBackbone& model, double d,
               EmaBuffers buffers = EmaBuffers::kCopy);

/// Parameters of a module (for the published-size test and reports).
std::int64_t CountParameters(const torch::nn::Module& m);

}  // namespace occ::train
