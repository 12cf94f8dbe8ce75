#pragma once

// ProtoOcc's prototype query decoder: class queries built from a learnable embedding and the two
// kinds of prototypes (Prototypes.hpp), one self-attention layer, class and mask heads, and in
// training robust prototype learning's noisy query groups (shared/spec/protoocc.md). Parameter
// names follow the released module.
#include <torch/torch.h>

namespace occ::train {

struct QueryDecoderOptions {
    std::int64_t classes = 20;     ///< one query per class
    std::int64_t channels = 80;    ///< the voxel features' (and the queries') width
    std::int64_t proto_dims = 32;  ///< the voxel head's features
    std::int64_t heads = 8;
    double attn_dropout = 0.1;
    double ema = 0.01;  ///< the scene-agnostic prototypes' momentum
    /// Robust prototype learning (training only): groups of `classes` extra queries whose
    /// scene-adaptive prototypes come from noised masks of the voxel head's argmax.
    int noisy_groups = 0;
    double mask_noise = 0.2;   ///< RPL_mask_noise_scale
    double scale_noise = 0.1;  ///< mask_noise_scale
};

struct QueryOutput {
    torch::Tensor classes;  ///< [B, Q, classes + 1] logits (the last: no object)
    torch::Tensor masks;    ///< [B, Q, X, Y, Z] mask logits at the voxel features' grid
    /// Training with noisy groups: each group's class and mask logits, shaped as above.
    std::vector<torch::Tensor> noisy_classes, noisy_masks;
};

/// The noised class masks of robust prototype learning, [B, groups x classes, X, Y, Z] bool, for
/// the voxel head's argmax `labels` [B, X, Y, Z], as the released prepare_for_RPL_shift: each
/// class mask of area a has every voxel of the grid flipped (XOR) with probability
/// mask_noise a / (X Y Z); then with probability 0.5 it is rescaled (ScaleMaskAsReleased, with
/// size (X, Y, Z) (1 + s) truncated + 1, s uniform in (-scale_noise, scale_noise]). The released
/// code also draws a shift of up to [10, 10, 3] voxels but never applies it; neither does this.
/// Random draws from torch's default generator.
torch::Tensor NoisyClassMasks(const torch::Tensor& labels, int groups, std::int64_t classes,
                              double mask_noise, double scale_noise);

/// The released rescaling of one mask [X, Y, Z] (bool) to `size` (per axis): the mask is resized
/// by nearest neighbour to a cube of side size[0] (the released call passes the first size
/// only), each voxel set there is moved by trunc((dims - size) / 2) per axis and clamped into
/// the grid.
torch::Tensor ScaleMaskAsReleased(const torch::Tensor& mask, const std::vector<std::int64_t>& size);

/// The self-attention mask of `groups` noisy groups before the `classes` matching queries (true:
/// not attended): the matching queries see only themselves; a noisy group sees itself and the
/// matching queries.
torch::Tensor NoisyGroupAttentionMask(int groups, std::int64_t classes);

/// In training mode a forward first moves the scene-agnostic bank (`prototype_EMA_feat`, an
/// Embedding as released: it is also a parameter, so the optimiser trains it as well) towards this
/// batch's scene-adaptive prototypes; `proto_first_flag` (a buffer here, so that a resumed run
/// continues exactly; the released code keeps it outside the state) marks the classes not seen yet.
class QueryDecoderImpl : public torch::nn::Module {
  public:
    explicit QueryDecoderImpl(const QueryDecoderOptions& options);
    /// voxels [B, channels, X, Y, Z] (the dual-branch encoder's output), the voxel head's logits
    /// [B, classes, X, Y, Z] and features [B, proto_dims, X, Y, Z]. `noisy_masks`: the noisy
    /// groups' masks in training (NoisyClassMasks' shape); undefined: drawn by NoisyClassMasks.
    QueryOutput forward(const torch::Tensor& voxels, const torch::Tensor& head_logits,
                        const torch::Tensor& head_features, torch::Tensor noisy_masks = {});

  private:
    // [groups x classes, proto_dims]: per group and class the batch's mean feature over the
    // voxels of the noisy mask (zeros when it is empty).
    torch::Tensor NoisyPrototypes(const torch::Tensor& masks, const torch::Tensor& features) const;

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
