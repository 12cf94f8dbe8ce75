#pragma once

// SSC backbones. A backbone maps a batch of input occupancy grids to per-voxel logits and
// features; the training loop and the methods only see this interface, so another backbone is
// one more class here.
#include <torch/torch.h>

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "Losses.hpp"

namespace occ::train {

class TermLog;

/// What a backbone reads of a batch: LiDAR models the input occupancy, camera models the image
/// and its geometry (CameraData.hpp's CameraBatch, float64 matrices).
struct ModelInput {
    ModelInput() = default;
    ModelInput(torch::Tensor occupancy_) : occupancy(std::move(occupancy_)) {}  // NOLINT: implicit
    torch::Tensor occupancy;  ///< [B, Z, X, Y] float (height as channels, as LMSCNet takes it)
    torch::Tensor image;      ///< [B, 3, H, W] float, normalised
    torch::Tensor p2, lidar2cam, post_rot, post_tran, bda;  ///< [B, 3, 4], [B, 4, 4], ...
    std::int64_t Size() const { return (occupancy.defined() ? occupancy : image).size(0); }
    ModelInput To(const torch::Device& device) const;
};

/// What a backbone returns for a batch.
struct SscOutput {
    /// [B, 20, X, Y, Z] at the grid the methods supervise (the training grid for LMSCNet; the
    /// voxel head's, half of it in every axis, for ProtoOcc)
    torch::Tensor logits;
    torch::Tensor features;  ///< [B, F, X, Y, Z] per-voxel features (for the prototype methods)
    std::vector<torch::Tensor>
        aux_logits;  ///< multi-scale heads: [B, 20, X/s, Y/s, Z/s], s = 2, 4, 8
    /// [B, 20, X', Y', Z'] class scores at the training grid where they are not the logits
    /// (ProtoOcc's query decoder, in eval mode); undefined: the logits predict.
    torch::Tensor scores;
    /// A backbone's own training outputs for its own loss terms (ProtoOcc: "query.classes",
    /// "query.masks", the noisy groups' "rpl.N.classes" / "rpl.N.masks", "depth").
    std::map<std::string, torch::Tensor> extra;
    /// What predicts: `scores` when defined, else `logits`.
    const torch::Tensor& Prediction() const { return scores.defined() ? scores : logits; }
};

/// The targets of one training step (on the device).
struct StepTargets {
    torch::Tensor target;            ///< [B, X, Y, Z] at the logits' grid, 255 ignored
    std::vector<torch::Tensor> aux;  ///< the multi-scale heads'
    torch::Tensor output;            ///< [B, X', Y', Z'] at the training grid (HeadScale() > 1)
    torch::Tensor depth;             ///< [B, h, w] LiDAR depth bins of camera models (-1: none)
};

/// The interface of every SSC backbone.
class SscBackbone : public torch::nn::Module {
  public:
    virtual SscOutput Forward(const ModelInput& input) = 0;
    /// A fresh copy with the same parameters and buffers (the EMA teacher), on `device`.
    virtual std::shared_ptr<SscBackbone> Copy(const torch::Device& device) const = 0;
    virtual std::string Name() const = 0;
    /// Channels of `SscOutput::features`.
    virtual std::int64_t FeatureDims() const = 0;
    /// The training grid over the logits' grid, per axis: 1, or 2 for ProtoOcc's voxel head.
    virtual int HeadScale() const { return 1; }
    /// True when Forward reads the image (ModelInput::image ...) instead of the occupancy.
    virtual bool ReadsImages() const { return false; }
    /// Parameters that a training forward changes in place (ProtoOcc's prototype bank): a
    /// multi-process run averages them over the ranks with the gradients, so that the ranks
    /// keep one model.
    virtual std::vector<torch::Tensor> ChangedByForward() { return {}; }
    /// L_base of this backbone for a method's `base` (its semantic loss, weights and scal terms):
    /// `base` on the logits and the multi-scale heads; a backbone with heads of its own adds their
    /// terms (with `base.semantic` in place of every CE term) and logs them into `log`.
    virtual torch::Tensor BaseLossOf(const SscOutput& out, const StepTargets& targets,
                                     const BaseLoss& base, TermLog* log) const {
        (void)log;
        return base(out.logits, targets.target, out.aux_logits, targets.aux);
    }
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

/// Copies every parameter and buffer of `from` into the same-named ones of `to` (a backbone's
/// Copy: the EMA teacher).
void CopyState(const torch::nn::Module& from, torch::nn::Module& to);

/// Parameters of a module (for the published-size test and reports).
std::int64_t CountParameters(const torch::nn::Module& m);

}  // namespace occ::train
