#include "Amp.hpp"

#include <ATen/autocast_mode.h>

#include "occ/core/Error.hpp"

namespace occ::train {

AmpMode ParseAmpMode(const std::string& name) {
    if (name == "off") return AmpMode::kOff;
    if (name == "bf16") return AmpMode::kBf16;
    if (name == "fp16") return AmpMode::kFp16;
    Fail("train.amp '", name, "': expected off, bf16 or fp16");
}

AutocastScope::AutocastScope(AmpMode mode, const torch::Device& device)
    : mode_(mode), cuda_(device.is_cuda()) {
    if (mode_ == AmpMode::kOff) return;
    const at::ScalarType dtype = mode_ == AmpMode::kBf16 ? at::kBFloat16 : at::kHalf;
    if (cuda_) {
        was_enabled_ = at::autocast::is_enabled();
        was_dtype_ = at::autocast::get_autocast_gpu_dtype();
        at::autocast::set_autocast_gpu_dtype(dtype);
        at::autocast::set_enabled(true);
    } else {
        was_enabled_ = at::autocast::is_cpu_enabled();
        was_dtype_ = at::autocast::get_autocast_cpu_dtype();
        at::autocast::set_autocast_cpu_dtype(dtype);
        at::autocast::set_cpu_enabled(true);
    }
    at::autocast::increment_nesting();
}

AutocastScope::~AutocastScope() {
    if (mode_ == AmpMode::kOff) return;
    // The cast weights are cached while autocast is on; the cache goes when the last scope ends.
    if (at::autocast::decrement_nesting() == 0) at::autocast::clear_cache();
    if (cuda_) {
        at::autocast::set_enabled(was_enabled_);
        at::autocast::set_autocast_gpu_dtype(was_dtype_);
    } else {
        at::autocast::set_cpu_enabled(was_enabled_);
        at::autocast::set_autocast_cpu_dtype(was_dtype_);
    }
}

bool LossScaler::Unscale(const std::vector<torch::Tensor>& parameters) {
    if (!enabled_) return true;
    torch::NoGradGuard no_grad;
    std::vector<torch::Tensor> ok;
    for (const torch::Tensor& p : parameters) {
        if (!p.grad().defined()) continue;
        p.mutable_grad().div_(scale_);
        ok.push_back(torch::isfinite(p.grad()).all());
    }
    const bool finite = ok.empty() || torch::stack(ok).all().item<bool>();  // one host sync
    if (!finite) {
        scale_ *= 0.5;
        good_ = 0;
        return false;
    }
    if (++good_ == 2000) {
        scale_ *= 2.0;
        good_ = 0;
    }
    return true;
}

}  // namespace occ::train
