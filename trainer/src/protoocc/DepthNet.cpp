#include "protoocc/DepthNet.hpp"

#include "occ/core/Error.hpp"

namespace occ::train {

namespace nn = torch::nn;

torch::Tensor CameraMlpInput(const torch::Tensor& p2, const torch::Tensor& lidar2cam,
                             const torch::Tensor& post_rot, const torch::Tensor& post_tran,
                             const torch::Tensor& bda) {
    std::vector<torch::Tensor> v;
    const auto pick = [&](const torch::Tensor& m, std::initializer_list<std::pair<int, int>> at) {
        for (const auto& [r, c] : at) v.push_back(m.select(-2, r).select(-1, c));
    };
    pick(p2, {{0, 0}, {1, 1}, {0, 2}, {1, 2}, {0, 3}, {1, 3}, {2, 3}});
    pick(post_rot, {{0, 0}, {0, 1}});
    v.push_back(post_tran.select(-1, 0));
    pick(post_rot, {{1, 0}, {1, 1}});
    v.push_back(post_tran.select(-1, 1));
    pick(bda, {{0, 0}, {0, 1}, {1, 0}, {1, 1}, {2, 2}, {0, 3}, {1, 3}, {2, 3}});
    const torch::Tensor cam2lidar = lidar2cam.to(torch::kDouble).inverse();
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 4; ++c) pick(cam2lidar, {{r, c}});
    std::vector<torch::Tensor> as_double;
    for (const torch::Tensor& t : v) as_double.push_back(t.to(torch::kDouble));
    return torch::stack(as_double, -1);
}

// Names as released: aspp1..aspp4.{atrous_conv, bn}, global_avg_pool.{1, 2}, conv1, bn1.
AsppImpl::AsppImpl(std::int64_t in, std::int64_t mid) {
    const int dilations[4] = {1, 6, 12, 18};
    for (int i = 0; i < 4; ++i) {
        nn::Sequential branch;
        const std::int64_t k = i == 0 ? 1 : 3;
        branch->push_back("atrous_conv", nn::Conv2d(nn::Conv2dOptions(in, mid, k)
                                                        .padding(i == 0 ? 0 : dilations[i])
                                                        .dilation(dilations[i])
                                                        .bias(false)));
        branch->push_back("bn", nn::BatchNorm2d(mid));
        branch->push_back("relu", nn::ReLU());
        branches_.push_back(register_module("aspp" + std::to_string(i + 1), branch));
    }
    pool_ =
        register_module("global_avg_pool",
                        nn::Sequential(nn::AdaptiveAvgPool2d(nn::AdaptiveAvgPool2dOptions({1, 1})),
                                       nn::Conv2d(nn::Conv2dOptions(in, mid, 1).bias(false)),
                                       nn::BatchNorm2d(mid), nn::ReLU()));
    conv1_ = register_module("conv1", nn::Conv2d(nn::Conv2dOptions(5 * mid, mid, 1).bias(false)));
    bn1_ = register_module("bn1", nn::BatchNorm2d(mid));
    dropout_ = register_module("dropout", nn::Dropout(0.5));
}

torch::Tensor AsppImpl::forward(const torch::Tensor& x) {
    std::vector<torch::Tensor> parts;
    for (nn::Sequential& b : branches_) parts.push_back(b->forward(x));
    // From 1 x 1, bilinear with aligned corners is a broadcast of the pooled value.
    parts.push_back(pool_->forward(x).expand({-1, -1, x.size(2), x.size(3)}));
    return dropout_(torch::relu(bn1_(conv1_(torch::cat(parts, 1)))));
}

DepthNetImpl::Gate DepthNetImpl::MakeGate(const std::string& mlp, const std::string& se,
                                          std::int64_t cam, std::int64_t mid) {
    Gate g;
    nn::Module& m = *register_module(mlp, std::make_shared<nn::Module>());
    g.fc1 = m.register_module("fc1", nn::Linear(cam, mid));
    g.fc2 = m.register_module("fc2", nn::Linear(mid, mid));
    nn::Module& s = *register_module(se, std::make_shared<nn::Module>());
    g.reduce = s.register_module("conv_reduce", nn::Conv2d(nn::Conv2dOptions(mid, mid, 1)));
    g.expand = s.register_module("conv_expand", nn::Conv2d(nn::Conv2dOptions(mid, mid, 1)));
    return g;
}

torch::Tensor DepthNetImpl::Apply(Gate g, const torch::Tensor& x, const torch::Tensor& cam) {
    const torch::Tensor se =
        g.fc2->forward(torch::relu(g.fc1->forward(cam))).unsqueeze(-1).unsqueeze(-1);
    return x * torch::sigmoid(g.expand->forward(torch::relu(g.reduce->forward(se))));
}

DepthNetImpl::DepthNetImpl(std::int64_t in, std::int64_t mid, std::int64_t context,
                           std::int64_t depth_bins, std::int64_t cam_channels) {
    reduce_conv_ = register_module(
        "reduce_conv", nn::Sequential(nn::Conv2d(nn::Conv2dOptions(in, mid, 3).padding(1)),
                                      nn::BatchNorm2d(mid), nn::ReLU()));
    context_conv_ = register_module("context_conv", nn::Conv2d(nn::Conv2dOptions(mid, context, 1)));
    bn_ = register_module("bn", nn::BatchNorm1d(cam_channels));
    depth_gate_ = MakeGate("depth_mlp", "depth_se", cam_channels, mid);
    context_gate_ = MakeGate("context_mlp", "context_se", cam_channels, mid);
    nn::Module& depth_conv = *register_module("depth_conv", std::make_shared<nn::Module>());
    for (int i = 0; i < 3; ++i)
        blocks_.push_back(
            depth_conv.register_module(std::to_string(i), ResNetBlock(mid, mid, 1, false)));
    aspp_ = depth_conv.register_module("3", Aspp(mid, mid));
    depth_out_ = depth_conv.register_module("5", nn::Conv2d(nn::Conv2dOptions(mid, depth_bins, 1)));
}

torch::Tensor DepthNetImpl::forward(const torch::Tensor& features, const torch::Tensor& mlp_input) {
    if (mlp_input.dim() != 2 || mlp_input.size(0) != features.size(0))
        Fail("depth net: camera numbers ", mlp_input.sizes(), " for features ", features.sizes());
    const torch::Tensor cam = bn_(mlp_input.to(features.scalar_type()));
    const torch::Tensor x = reduce_conv_->forward(features);
    const torch::Tensor context = context_conv_(Apply(context_gate_, x, cam));
    torch::Tensor depth = Apply(depth_gate_, x, cam);
    for (ResNetBlock& b : blocks_) depth = b->forward(depth);
    depth = depth_out_(aspp_->forward(depth));
    return torch::cat({depth, context}, 1);
}

torch::Tensor DepthBceLoss(const torch::Tensor& probs, const torch::Tensor& targets) {
    const std::int64_t bins = probs.size(1);
    if (targets.dim() != 3 || targets.size(0) != probs.size(0) ||
        targets.size(1) != probs.size(2) || targets.size(2) != probs.size(3))
        Fail("depth loss: targets ", targets.sizes(), " for depth probabilities ", probs.sizes());
    const torch::Tensor p = probs.permute({0, 2, 3, 1}).reshape({-1, bins});
    const torch::Tensor t = targets.reshape(-1).to(torch::kLong);
    const torch::Tensor fg = (t >= 0).nonzero().squeeze(1);
    const torch::Tensor pf = p.index_select(0, fg);
    const torch::Tensor onehot =
        torch::one_hot(t.index_select(0, fg), bins).to(probs.scalar_type());
    const torch::Tensor bce = -(onehot * torch::log(pf).clamp_min(-100) +
                                (1 - onehot) * torch::log(1 - pf).clamp_min(-100));
    return bce.sum() / std::max<std::int64_t>(1, fg.size(0));
}

}  // namespace occ::train
