#include "protoocc/ResNet.hpp"

#include <map>
#include <set>

#include "occ/core/Error.hpp"
#include "occ/core/Sha256.hpp"
#include "occ/io/Files.hpp"

namespace occ::train {

namespace {

namespace nn = torch::nn;

nn::Conv2d Conv(std::int64_t in, std::int64_t out, std::int64_t k, std::int64_t stride) {
    return nn::Conv2d(nn::Conv2dOptions(in, out, k).stride(stride).padding(k / 2).bias(false));
}

struct Depth {
    std::vector<int> blocks;
    bool bottleneck;
};

Depth DepthOf(const std::string& name) {
    static const std::map<std::string, Depth> depths = {{"resnet18", {{2, 2, 2, 2}, false}},
                                                        {"resnet34", {{3, 4, 6, 3}, false}},
                                                        {"resnet50", {{3, 4, 6, 3}, true}},
                                                        {"resnet101", {{3, 4, 23, 3}, true}}};
    const auto it = depths.find(name);
    if (it == depths.end())
        Fail("image backbone '", name, "': expected resnet18, resnet34, resnet50 or resnet101");
    return it->second;
}

}  // namespace

ResNetBlockImpl::ResNetBlockImpl(std::int64_t in, std::int64_t planes, std::int64_t stride,
                                 bool bottleneck)
    : bottleneck_(bottleneck) {
    const std::int64_t out = bottleneck ? planes * 4 : planes;
    if (bottleneck) {
        conv1_ = register_module("conv1", Conv(in, planes, 1, 1));
        bn1_ = register_module("bn1", nn::BatchNorm2d(planes));
        conv2_ = register_module("conv2", Conv(planes, planes, 3, stride));
        bn2_ = register_module("bn2", nn::BatchNorm2d(planes));
        conv3_ = register_module("conv3", Conv(planes, out, 1, 1));
        bn3_ = register_module("bn3", nn::BatchNorm2d(out));
    } else {
        conv1_ = register_module("conv1", Conv(in, planes, 3, stride));
        bn1_ = register_module("bn1", nn::BatchNorm2d(planes));
        conv2_ = register_module("conv2", Conv(planes, planes, 3, 1));
        bn2_ = register_module("bn2", nn::BatchNorm2d(planes));
    }
    if (stride != 1 || in != out)
        downsample_ = register_module(
            "downsample", nn::Sequential(Conv(in, out, 1, stride), nn::BatchNorm2d(out)));
}

torch::Tensor ResNetBlockImpl::forward(const torch::Tensor& x) {
    torch::Tensor y = torch::relu(bn1_(conv1_(x)));
    y = bn2_(conv2_(y));
    if (bottleneck_) y = bn3_(conv3_(torch::relu(y)));
    return torch::relu(y + (downsample_ ? downsample_->forward(x) : x));
}

ResNetImpl::ResNetImpl(const ResNetOptions& options) {
    const Depth depth = DepthOf(options.depth);
    if (options.width < 1 || options.width > 1024)
        Fail("image backbone width ", options.width, ": must be in 1..1024");
    conv1_ = register_module(
        "conv1",
        nn::Conv2d(nn::Conv2dOptions(3, options.width, 7).stride(2).padding(3).bias(false)));
    bn1_ = register_module("bn1", nn::BatchNorm2d(options.width));
    std::int64_t in = options.width;
    for (std::size_t s = 0; s < 4; ++s) {
        const std::int64_t planes = options.width << s;
        nn::Sequential layer;
        for (int b = 0; b < depth.blocks[s]; ++b) {
            layer->push_back(ResNetBlock(in, planes, b == 0 && s > 0 ? 2 : 1, depth.bottleneck));
            in = depth.bottleneck ? planes * 4 : planes;
        }
        layers_.push_back(register_module("layer" + std::to_string(s + 1), layer));
        channels_.push_back(in);
    }
}

std::vector<torch::Tensor> ResNetImpl::forward(const torch::Tensor& images) {
    torch::Tensor x = torch::relu(bn1_(conv1_(images)));
    x = torch::max_pool2d(x, 3, 2, 1);
    std::vector<torch::Tensor> stages;
    for (nn::Sequential& layer : layers_) {
        x = layer->forward(x);
        stages.push_back(x);
    }
    return stages;
}

std::string LoadStateDict(torch::nn::Module& module, const std::filesystem::path& file) {
    const std::vector<std::uint8_t> bytes = io::ReadBytes(file);
    const std::string what = file.string();
    c10::IValue value;
    try {
        value = torch::pickle_load(std::vector<char>(bytes.begin(), bytes.end()));
    } catch (const c10::Error& e) {
        Fail(what, ": not a torch.save file (", e.what_without_backtrace(), ")");
    }
    if (!value.isGenericDict())
        Fail(what, ": not a plain dict of tensors (save dict(model.state_dict()))");
    std::map<std::string, torch::Tensor> saved;
    for (const auto& entry : value.toGenericDict()) {
        if (!entry.key().isString() || !entry.value().isTensor())
            Fail(what, ": not a plain dict of name -> tensor");
        saved[entry.key().toStringRef()] = entry.value().toTensor();
    }
    std::map<std::string, torch::Tensor> own;
    for (const auto& p : module.named_parameters()) own[p.key()] = p.value();
    for (const auto& b : module.named_buffers()) own[b.key()] = b.value();
    std::vector<std::string> missing, unexpected;
    for (const auto& [name, t] : own)
        if (saved.count(name) == 0) missing.push_back(name);
    for (const auto& [name, t] : saved)
        if (own.count(name) == 0 && name.rfind("fc.", 0) != 0) unexpected.push_back(name);
    const auto some = [](const std::vector<std::string>& v) {
        std::string s;
        for (std::size_t i = 0; i < v.size() && i < 3; ++i) s += (i ? ", " : "") + v[i];
        return v.size() > 3 ? s + Str(" and ", v.size() - 3, " more") : s;
    };
    if (!missing.empty())
        Fail(what, ": lacks ", missing.size(), " weights the model has (", some(missing), ")");
    if (!unexpected.empty())
        Fail(what, ": holds ", unexpected.size(), " weights the model does not have (",
             some(unexpected), ")");
    torch::NoGradGuard no_grad;
    for (auto& [name, t] : own) {
        const torch::Tensor& s = saved.at(name);
        if (s.sizes() != t.sizes())
            Fail(what, ": ", name, " has shape ", s.sizes(), ", the model's is ", t.sizes());
        t.copy_(s.to(t.dtype()));
    }
    return Sha256::Hex(bytes.data(), bytes.size());
}

}  // namespace occ::train
