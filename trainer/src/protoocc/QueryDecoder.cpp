#include "protoocc/QueryDecoder.hpp"

#include "occ/core/Error.hpp"
#include "protoocc/Prototypes.hpp"

namespace occ::train {

namespace nn = torch::nn;

namespace {

nn::Sequential Mlp3(std::int64_t in, std::int64_t width) {
    return nn::Sequential(nn::Linear(in, width), nn::ReLU(), nn::Linear(width, width), nn::ReLU(),
                          nn::Linear(width, width));
}

}  // namespace

QueryDecoderImpl::QueryDecoderImpl(const QueryDecoderOptions& o) : o_(o) {
    if (o.channels % o.heads != 0)
        Fail("query decoder: ", o.channels, " channels do not split into ", o.heads, " heads");
    post_norm_ = register_module("post_norm", nn::LayerNorm(nn::LayerNormOptions({o.channels})));
    query_feat_ = register_module("query_feat", nn::Embedding(o.classes, o.channels));
    bank_ = register_module("prototype_EMA_feat", nn::Embedding(o.classes, o.proto_dims));
    // 1 = not seen yet; a floating buffer, so that to(dtype) keeps it a flag.
    first_ = register_buffer("proto_first_flag", torch::ones({o.classes}));
    global_ = register_module("global_protoEMA_agg", Mlp3(o.proto_dims, o.channels));
    local_ = register_module("local_protoEMA_agg", Mlp3(o.proto_dims, o.channels));
    embed_ = register_module("for_query_embed", Mlp3(o.channels, o.channels));
    nn::Module& attn = *register_module("query_self_attn", std::make_shared<nn::Module>());
    nn::Module& decoder = *attn.register_module("decoder", std::make_shared<nn::Module>());
    nn::Module& layers = *decoder.register_module("layers", std::make_shared<nn::Module>());
    nn::Module& layer = *layers.register_module("0", std::make_shared<nn::Module>());
    nn::Module& attentions = *layer.register_module("attentions", std::make_shared<nn::Module>());
    nn::Module& first_attention = *attentions.register_module("0", std::make_shared<nn::Module>());
    attn_ = first_attention.register_module(
        "attn", nn::MultiheadAttention(
                    nn::MultiheadAttentionOptions(o.channels, o.heads).dropout(o.attn_dropout)));
    nn::Module& norms = *layer.register_module("norms", std::make_shared<nn::Module>());
    attn_norm_ = norms.register_module("0", nn::LayerNorm(nn::LayerNormOptions({o.channels})));
    cls_embed_ = register_module("cls_embed", nn::Linear(o.channels, o.classes + 1));
    mask_embed_ = register_module("mask_embed", Mlp3(o.channels, o.channels));
}

QueryOutput QueryDecoderImpl::forward(const torch::Tensor& voxels, const torch::Tensor& head_logits,
                                      const torch::Tensor& head_features) {
    const std::int64_t batch = voxels.size(0);
    const torch::Tensor adaptive = AdaptivePrototypes(head_logits, head_features);
    if (is_training()) MovePrototypeBank(bank_->weight, first_, adaptive, o_.ema);
    const torch::Tensor q0 = query_feat_->weight + global_->forward(bank_->weight) +
                             local_->forward(adaptive.to(bank_->weight.dtype()));
    torch::Tensor q = embed_->forward(q0).unsqueeze(1).expand({-1, batch, -1});  // [Q, B, C]
    // One self-attention layer, operation order (self_attn, norm), residual inside the attention.
    q = attn_norm_(q + std::get<0>(attn_->forward(q, q, q)));
    const torch::Tensor out = post_norm_(q).transpose(0, 1);  // [B, Q, C]
    return {cls_embed_(out),
            torch::einsum("bqc,bcxyz->bqxyz", {mask_embed_->forward(out), voxels})};
}

torch::Tensor SemanticScores(const QueryOutput& out, const std::vector<std::int64_t>& dims) {
    const torch::Tensor masks = torch::nn::functional::interpolate(
        out.masks, torch::nn::functional::InterpolateFuncOptions()
                       .size(dims)
                       .mode(torch::kTrilinear)
                       .align_corners(true));
    const torch::Tensor cls = torch::softmax(out.classes, -1);
    const torch::Tensor objects = cls.narrow(-1, 0, cls.size(-1) - 1);
    return torch::einsum("bqc,bqxyz->bcxyz", {objects, torch::sigmoid(masks)});
}

}  // namespace occ::train
