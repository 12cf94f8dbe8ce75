#include "protoocc/QueryDecoder.hpp"

#include <limits>

#include "occ/core/Error.hpp"
#include "protoocc/Precision.hpp"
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
                                      const torch::Tensor& head_features,
                                      torch::Tensor noisy_masks) {
    const std::int64_t batch = voxels.size(0), classes = o_.classes;
    const torch::Tensor adaptive = AdaptivePrototypes(head_logits, head_features);
    const bool noisy = is_training() && o_.noisy_groups > 0;
    const std::int64_t groups = noisy ? o_.noisy_groups : 0;
    torch::Tensor local = adaptive.to(bank_->weight.dtype());
    if (noisy) {
        if (!noisy_masks.defined())
            noisy_masks = NoisyClassMasks(head_logits.detach().argmax(1), o_.noisy_groups, classes,
                                          o_.mask_noise, o_.scale_noise);
        local = torch::cat({NoisyPrototypes(noisy_masks, head_features).to(local.dtype()), local});
    }
    if (is_training()) MovePrototypeBank(bank_->weight, first_, adaptive, o_.ema);
    const torch::Tensor q0 = query_feat_->weight.repeat({groups + 1, 1}) +
                             global_->forward(bank_->weight).repeat({groups + 1, 1}) +
                             local_->forward(local);
    torch::Tensor q = embed_->forward(q0).unsqueeze(1).expand({-1, batch, -1});  // [Q, B, C]
    // One self-attention layer, operation order (self_attn, norm), residual inside the attention.
    // LibTorch 1.13's MultiheadAttention adds attn_mask to the scores (a bool mask would add 1),
    // so the blocked pairs go in as -inf, which is what PyTorch's boolean mask means.
    torch::Tensor mask;
    if (noisy)
        mask = torch::zeros({q.size(0), q.size(0)}, q.options())
                   .masked_fill(NoisyGroupAttentionMask(o_.noisy_groups, classes).to(q.device()),
                                -std::numeric_limits<double>::infinity());
    q = LayerNormInWeightType(attn_norm_,
                              q + std::get<0>(attn_->forward(q, q, q, {}, false, mask)));
    const torch::Tensor out = LayerNormInWeightType(post_norm_, q).transpose(0, 1);  // [B, Q, C]
    const torch::Tensor cls = cls_embed_(out);
    const torch::Tensor masks =
        torch::einsum("bqc,bcxyz->bqxyz", {mask_embed_->forward(out), voxels});
    QueryOutput r{cls.narrow(1, groups * classes, classes),
                  masks.narrow(1, groups * classes, classes),
                  {},
                  {}};
    for (std::int64_t g = 0; g < groups; ++g) {
        r.noisy_classes.push_back(cls.narrow(1, g * classes, classes));
        r.noisy_masks.push_back(masks.narrow(1, g * classes, classes));
    }
    return r;
}

torch::Tensor QueryDecoderImpl::NoisyPrototypes(const torch::Tensor& masks,
                                                const torch::Tensor& features) const {
    const std::int64_t dims = features.size(1);
    const torch::Tensor f = features.permute({0, 2, 3, 4, 1}).reshape({-1, dims});
    std::vector<torch::Tensor> rows;
    for (std::int64_t i = 0; i < masks.size(1); ++i) {
        const torch::Tensor at = masks.select(1, i).reshape({-1}).nonzero().squeeze(1);
        rows.push_back(at.size(0) == 0 ? torch::zeros({dims}, features.options())
                                       : f.index_select(0, at).mean(0));
    }
    return torch::stack(rows);
}

torch::Tensor ScaleMaskAsReleased(const torch::Tensor& mask,
                                  const std::vector<std::int64_t>& size) {
    namespace F = torch::nn::functional;
    const std::int64_t side = size.at(0);
    const torch::Tensor cube = F::interpolate(mask.to(torch::kFloat).unsqueeze(0).unsqueeze(0),
                                              F::InterpolateFuncOptions()
                                                  .size(std::vector<std::int64_t>{side, side, side})
                                                  .mode(torch::kNearest))[0][0];
    const torch::Tensor at = (cube > 0.5).nonzero();  // [n, 3]
    torch::Tensor out = torch::zeros_like(mask, torch::kBool);
    if (at.size(0) == 0) return out;
    std::vector<torch::Tensor> axes;
    for (std::int64_t a = 0; a < 3; ++a) {
        const std::int64_t dim = mask.size(a);
        // trunc((dim - size) * 0.5): the released .long() of a float, toward zero.
        const auto shift = static_cast<std::int64_t>(
            static_cast<double>(dim - size.at(static_cast<std::size_t>(a))) * 0.5);
        axes.push_back((at.select(1, a) + shift).clamp(0, dim - 1));
    }
    out.index_put_({axes[0], axes[1], axes[2]}, true);
    return out;
}

torch::Tensor NoisyClassMasks(const torch::Tensor& labels, int groups, std::int64_t classes,
                              double mask_noise, double scale_noise) {
    torch::NoGradGuard no_grad;
    const std::int64_t batch = labels.size(0);
    const std::vector<std::int64_t> dims = {labels.size(1), labels.size(2), labels.size(3)};
    const double volume = static_cast<double>(dims[0] * dims[1] * dims[2]);
    // [B, G x C, X, Y, Z]: class c of group g at g * C + c, as the released repeat.
    const torch::Tensor cls = torch::arange(classes, labels.options()).view({1, classes, 1, 1, 1});
    torch::Tensor masks = (labels.unsqueeze(1) == cls).repeat({1, groups, 1, 1, 1});
    const torch::Tensor flat = masks.flatten(0, 1);  // [M, X, Y, Z]
    const torch::Tensor areas = flat.flatten(1).sum(1).to(torch::kDouble);
    const torch::Tensor ratio = areas * mask_noise / volume;
    const torch::Tensor flips =
        torch::rand(flat.sizes(),
                    torch::TensorOptions().dtype(torch::kDouble).device(flat.device())) <
        ratio.view({-1, 1, 1, 1});
    const torch::Tensor noised = torch::logical_xor(flat, flips);
    const torch::Tensor is_scale = torch::rand({flat.size(0)}, torch::kDouble);
    const torch::Tensor s = (1.0 - torch::rand({flat.size(0)}, torch::kDouble) * 2.0) * scale_noise;
    std::vector<torch::Tensor> out;
    for (std::int64_t m = 0; m < flat.size(0); ++m) {
        if (is_scale[m].item<double>() <= 0.5) {
            out.push_back(noised[m]);
            continue;
        }
        const double f = 1.0 + s[m].item<double>();
        std::vector<std::int64_t> size;
        for (const std::int64_t d : dims)
            size.push_back(static_cast<std::int64_t>(static_cast<double>(d) * f) + 1);
        out.push_back(ScaleMaskAsReleased(noised[m], size));
    }
    return torch::stack(out).view({batch, groups * classes, dims[0], dims[1], dims[2]});
}

torch::Tensor NoisyGroupAttentionMask(int groups, std::int64_t classes) {
    const std::int64_t pad = groups * classes, total = pad + classes;
    torch::Tensor m = torch::zeros({total, total}, torch::kBool);
    if (groups == 0) return m;
    m.narrow(0, pad, classes).narrow(1, 0, pad).fill_(true);
    for (std::int64_t g = 0; g < groups; ++g) {
        torch::Tensor rows = m.narrow(0, g * classes, classes);
        if (g + 1 < groups) rows.narrow(1, (g + 1) * classes, pad - (g + 1) * classes).fill_(true);
        if (g > 0) rows.narrow(1, 0, g * classes).fill_(true);
    }
    return m;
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
