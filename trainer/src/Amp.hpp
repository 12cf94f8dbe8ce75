#pragma once

// Automatic mixed precision (train.amp): the forward pass and the losses under LibTorch's
// autocast, and for fp16 a dynamic loss scale (LibTorch 1.13 has no GradScaler in C++; this is
// torch.cuda.amp.GradScaler's rule: start at 2^16, halve and skip the step when a gradient is not
// finite, double after 2000 finite steps).
#include <torch/torch.h>

#include <string>

namespace occ::train {

enum class AmpMode { kOff, kBf16, kFp16 };
/// "off" | "bf16" | "fp16"; occ::Error otherwise.
AmpMode ParseAmpMode(const std::string& name);

/// Autocast on `device` while alive (bf16: CPU or CUDA; fp16: CUDA only, checked by the trainer).
class AutocastScope {
  public:
    AutocastScope(AmpMode mode, const torch::Device& device);
    ~AutocastScope();
    AutocastScope(const AutocastScope&) = delete;
    AutocastScope& operator=(const AutocastScope&) = delete;

  private:
    AmpMode mode_;
    bool cuda_ = false;
    bool was_enabled_ = false;
    at::ScalarType was_dtype_ = at::kFloat;
};

class LossScaler {
  public:
    explicit LossScaler(bool enabled) : enabled_(enabled) {}
    bool Enabled() const { return enabled_; }
    double Scale() const { return enabled_ ? scale_ : 1.0; }
    /// Divides the gradients by the scale; false (and the scale halved) when one is not finite:
    /// the step is then skipped. Counts finite steps and doubles the scale after 2000.
    bool Unscale(const std::vector<torch::Tensor>& parameters);
    double& State() { return scale_; }  ///< saved in checkpoints
    std::int64_t& Good() { return good_; }

  private:
    bool enabled_;
    double scale_ = 65536.0;
    std::int64_t good_ = 0;
};

}  // namespace occ::train
