#pragma once

// Mixed precision (train.amp) inside ProtoOcc's blocks.
#include <torch/torch.h>

namespace occ::train {

/// LayerNorm in its parameters' dtype: LibTorch 1.13's CPU layer_norm refuses bf16 input with
/// float32 weights, which is what autocast hands it. A no-op without autocast.
inline torch::Tensor LayerNormInWeightType(torch::nn::LayerNorm& norm, const torch::Tensor& x) {
    return norm->forward(x.to(norm->weight.scalar_type()));
}

}  // namespace occ::train
