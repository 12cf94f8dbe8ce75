#pragma once

// ProtoOcc's prototype query decoder, without robust prototype learning's noisy groups (yet):
// class queries built from a learnable embedding and the two kinds of prototypes
// (Prototypes.hpp), one self-attention layer, class and mask heads (shared/spec/protoocc.md).
// Parameter names follow the released module.
#include <torch/torch.h>

namespace occ::train {

struct QueryDecoderOptions {
    std::int64_t classes = 20;     ///< one query per class
    std::int64_t channels = 80;    ///< the voxel features' (and the queries') width
    std::int64_t proto_dims = 32;  ///< the voxel head's features
    std::int64_t heads = 8;
    double attn_dropout = 0.1;
    double ema = 0.01;  ///< the scene-agnostic prototypes' momentum
};

struct QueryOutput {
    torch::Tensor classes;  ///< [B, Q, classes + 1] logits (the last: no object)
    torch::Tensor masks;    ///< [B, Q, X, Y, Z] mask logits at the voxel features' grid
};

/// In training mode a forward first moves the scene-agnostic bank (`prototype_EMA_feat`, an
/// Embedding as released: it is also a parameter, so the optimiser trains it as well) towards this
/// batch's scene-adaptive prototypes; `proto_first_flag` (a buffer here, so that a resumed run
/// continues exactly; the released code keeps it outside the state) marks the classes not seen yet.
class QueryDecoderImpl : public torch::nn::Module {
  public:
    explicit QueryDecoderImpl(const QueryDecoderOptions& options);
    /// voxels [B, channels, X, Y, Z] (the dual-branch encoder's output), the voxel head's logits
    /// [B, classes, X, Y, Z] and features [B, proto_dims, X, Y, Z].
    QueryOutput forward(const torch::Tensor& voxels, const torch::Tensor& head_logits,
                        const torch::Tensor& head_features);

  private:
    QueryDecoderOptions o_;
    torch::nn::Embedding query_feat_{nullptr}, bank_{nullptr};
    torch::Tensor first_;
    torch::nn::Sequential global_{nullptr}, local_{nullptr}, embed_{nullptr}, mask_embed_{nullptr};
    torch::nn::MultiheadAttention attn_{nullptr};
    torch::nn::LayerNorm attn_norm_{nullptr}, post_norm_{nullptr};
    torch::nn::Linear cls_embed_{nullptr};
};
TORCH_MODULE(QueryDecoder);

/// The semantic scores [B, classes, X', Y', Z'] of a decoder output at the output grid `dims`:
/// the mask logits upsampled trilinearly (aligned corners), then sum over the queries of
/// softmax(class logits) without the no-object column times sigmoid(mask). Argmax gives the labels.
torch::Tensor SemanticScores(const QueryOutput& out, const std::vector<std::int64_t>& dims);

}  // namespace occ::train
