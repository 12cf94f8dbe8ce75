#include "Model.hpp"

#include <atomic>

#include "occ/core/Error.hpp"

namespace occ::train {

ModelInput ModelInput::To(const torch::Device& device) const {
    const auto move = [&](const torch::Tensor& t) { return t.defined() ? t.to(device) : t; };
    ModelInput m;
    m.occupancy = move(occupancy);
    m.image = move(image);
    m.p2 = move(p2);
    m.lidar2cam = move(lidar2cam);
    m.post_rot = move(post_rot);
    m.post_tran = move(post_tran);
    m.bda = move(bda);
    return m;
}

namespace nn = torch::nn;

void CopyState(const torch::nn::Module& from, torch::nn::Module& to) {
    torch::NoGradGuard no_grad;
    const auto params = from.named_parameters(true);
    for (auto& p : to.named_parameters(true)) p.value().copy_(params[p.key()]);
    const auto buffers = from.named_buffers(true);
    for (auto& b : to.named_buffers(true)) b.value().copy_(buffers[b.key()]);
}

std::int64_t CountParameters(const torch::nn::Module& m) {
    std::int64_t n = 0;
    for (const torch::Tensor& p : m.parameters()) n += p.numel();
    return n;
}

namespace {
std::atomic<Conv3dKernel> g_conv3d{Conv3dKernel::kOneDnn};
}  // namespace

void SetConv3dKernel(Conv3dKernel kernel) { g_conv3d.store(kernel); }
Conv3dKernel GetConv3dKernel() { return g_conv3d.load(); }
Conv3dKernel ParseConv3dKernel(const std::string& name) {
    if (name == "onednn") return Conv3dKernel::kOneDnn;
    if (name == "native") return Conv3dKernel::kNative;
    FailUsage("--conv3d: expected onednn or native, got '", name, "'");
}

EmaBuffers ParseEmaBuffers(const std::string& name) {
    if (name == "copy") return EmaBuffers::kCopy;
    if (name == "average") return EmaBuffers::kAverage;
    Fail("train.ema_buffers: expected copy or average, got '", name, "'");
}

void UpdateEma(SscBackbone& ema, const SscBackbone& model, double d, EmaBuffers mode) {
    torch::NoGradGuard no_grad;
    const auto params = model.named_parameters(true);
    for (auto& p : ema.named_parameters(true)) p.value().mul_(d).add_(params[p.key()], 1.0 - d);
    // Averaging BatchNorm's statistics carries the initial running_var of 1 (d^t of it) long
    // after the student's true variances have become far smaller: with d = 0.97 the teacher's
    // bn1 variances were 44x the student's at epoch 10 of cpu-methods and its valid IoU 0.0
    // (issue #28). Copying keeps them current; the weights they normalise are the average.
    const auto buffers = model.named_buffers(true);
    for (auto& b : ema.named_buffers(true)) {
        if (b.value().is_floating_point() && mode == EmaBuffers::kAverage)
            b.value().mul_(d).add_(buffers[b.key()], 1.0 - d);
        else
            b.value().copy_(buffers[b.key()]);
    }
}

namespace {

// conv(x) with the heads' symmetric padding and dilation, through oneDNN where that is the
// setting and the tensor is a CPU float one (see Conv3dKernel).
torch::Tensor Conv3d(nn::Conv3d& conv, const torch::Tensor& x, std::int64_t padding,
                     std::int64_t dilation) {
    if (g_conv3d.load(std::memory_order_relaxed) == Conv3dKernel::kOneDnn && x.device().is_cpu() &&
        x.scalar_type() == torch::kFloat && !x.is_mkldnn() &&
        at::globalContext().userEnabledMkldnn()) {
        const c10::optional<torch::Tensor> bias =
            conv->bias.defined() ? c10::optional<torch::Tensor>(conv->bias) : c10::nullopt;
        return at::mkldnn_convolution(x.contiguous(), conv->weight, bias,
                                      {padding, padding, padding}, {1, 1, 1},
                                      {dilation, dilation, dilation}, 1);
    }
    return conv->forward(x);
}

nn::Conv2d Conv(int in, int out) { return nn::Conv2d(nn::Conv2dOptions(in, out, 3).padding(1)); }
nn::ConvTranspose2d Up(int in, int out, int kernel, int stride, int padding) {
    return nn::ConvTranspose2d(
        nn::ConvTranspose2dOptions(in, out, kernel).stride(stride).padding(padding));
}

// LMSCNet's SegmentationHead: 2D features [B, C, X, Y] seen as a 3D volume [B, 1, C, X, Y].
class SegHeadImpl : public nn::Module {
  public:
    SegHeadImpl(int planes, int num_classes, std::vector<int> dilations)
        : dilations_(std::move(dilations)) {
        conv0_ = register_module("conv0", nn::Conv3d(nn::Conv3dOptions(1, planes, 3).padding(1)));
        for (std::size_t i = 0; i < dilations_.size(); ++i) {
            const int d = dilations_[i];
            const std::string n = std::to_string(i);
            conv1_.push_back(register_module(
                "conv1_" + n,
                nn::Conv3d(
                    nn::Conv3dOptions(planes, planes, 3).padding(d).dilation(d).bias(false))));
            bn1_.push_back(register_module("bn1_" + n, nn::BatchNorm3d(planes)));
            conv2_.push_back(register_module(
                "conv2_" + n,
                nn::Conv3d(
                    nn::Conv3dOptions(planes, planes, 3).padding(d).dilation(d).bias(false))));
            bn2_.push_back(register_module("bn2_" + n, nn::BatchNorm3d(planes)));
        }
        classes_ = register_module(
            "conv_classes", nn::Conv3d(nn::Conv3dOptions(planes, num_classes, 3).padding(1)));
    }
    // Returns (logits, features), both [B, *, Z, X, Y].
    std::pair<torch::Tensor, torch::Tensor> forward(const torch::Tensor& x2d) {
        torch::Tensor x = torch::relu(Conv3d(conv0_, x2d.unsqueeze(1), 1, 1));
        torch::Tensor y;
        for (std::size_t i = 0; i < dilations_.size(); ++i) {
            const int d = dilations_[i];
            torch::Tensor b = torch::relu(bn1_[i](Conv3d(conv1_[i], x, d, d)));
            b = bn2_[i](Conv3d(conv2_[i], b, d, d));
            y = i == 0 ? b : y + b;
        }
        const torch::Tensor features = torch::relu(y + x);
        return {Conv3d(classes_, features, 1, 1), features};
    }

  private:
    std::vector<int> dilations_;
    nn::Conv3d conv0_{nullptr}, classes_{nullptr};
    std::vector<nn::Conv3d> conv1_, conv2_;
    std::vector<nn::BatchNorm3d> bn1_, bn2_;
};
TORCH_MODULE(SegHead);

class Lmscnet : public SscBackbone {
  public:
    Lmscnet(int height, int num_classes, bool multi_scale, int head_width)
        : height_(height), classes_(num_classes), multi_(multi_scale), width_(head_width) {
        const int f = height;
        const int f15 = f * 3 / 2, f2 = 2 * f, f25 = f * 5 / 2;
        if (f < 8 || f % 8 != 0)
            Fail("LMSCNet needs a grid height that is a multiple of 8, got ", f);
        enc1_a_ = register_module("enc1_a", Conv(f, f));
        enc1_b_ = register_module("enc1_b", Conv(f, f));
        enc2_a_ = register_module("enc2_a", Conv(f, f15));
        enc2_b_ = register_module("enc2_b", Conv(f15, f15));
        enc3_a_ = register_module("enc3_a", Conv(f15, f2));
        enc3_b_ = register_module("enc3_b", Conv(f2, f2));
        enc4_a_ = register_module("enc4_a", Conv(f2, f25));
        enc4_b_ = register_module("enc4_b", Conv(f25, f25));
        // The scale-s outputs have the grid height at that scale as channels: f/2, f/4, f/8.
        const int h2 = f / 2, h4 = f / 4, h8 = f / 8;
        out_1_8_ = register_module("conv_out_scale_1_8", Conv(f25, h8));
        up_1_8_1_2_ = register_module("deconv_1_8__1_2", Up(h8, h8, 4, 4, 0));
        up_1_8_1_1_ = register_module("deconv_1_8__1_1", Up(h8, h8, 8, 8, 0));
        up_1_8_ = register_module("deconv1_8", Up(h8, h8, 6, 2, 2));
        conv_1_4_ = register_module("conv1_4", Conv(f2 + h8, f2));
        out_1_4_ = register_module("conv_out_scale_1_4", Conv(f2, h4));
        up_1_4_1_1_ = register_module("deconv_1_4__1_1", Up(h4, h4, 4, 4, 0));
        up_1_4_ = register_module("deconv1_4", Up(h4, h4, 6, 2, 2));
        conv_1_2_ = register_module("conv1_2", Conv(f15 + h4 + h8, f15));
        out_1_2_ = register_module("conv_out_scale_1_2", Conv(f15, h2));
        up_1_2_ = register_module("deconv1_2", Up(h2, h2, 6, 2, 2));
        conv_1_1_ = register_module("conv1_1", Conv(f + h2 + h4 + h8, f));
        head_1_1_ = register_module("seg_head_1_1",
                                    SegHead(width_, num_classes, std::vector<int>{1, 2, 3}));
        if (multi_) {
            head_1_2_ = register_module("seg_head_1_2",
                                        SegHead(width_, num_classes, std::vector<int>{1, 2, 3}));
            head_1_4_ = register_module("seg_head_1_4",
                                        SegHead(width_, num_classes, std::vector<int>{1, 2, 3}));
            head_1_8_ = register_module("seg_head_1_8",
                                        SegHead(width_, num_classes, std::vector<int>{1, 2, 3}));
        }
        InitWeights();
    }

    SscOutput Forward(const ModelInput& batch) override {
        namespace F = torch::nn::functional;
        const torch::Tensor& input = batch.occupancy;
        const auto pool = [](const torch::Tensor& t) {
            return F::max_pool2d(t, F::MaxPool2dFuncOptions(2));
        };
        const torch::Tensor s11 = torch::relu(enc1_b_(torch::relu(enc1_a_(input))));
        const torch::Tensor s12 = torch::relu(enc2_b_(torch::relu(enc2_a_(pool(s11)))));
        const torch::Tensor s14 = torch::relu(enc3_b_(torch::relu(enc3_a_(pool(s12)))));
        const torch::Tensor s18 = torch::relu(enc4_b_(torch::relu(enc4_a_(pool(s14)))));
        const torch::Tensor o18 = out_1_8_(s18);
        torch::Tensor out = torch::relu(conv_1_4_(torch::cat({up_1_8_(o18), s14}, 1)));
        const torch::Tensor o14 = out_1_4_(out);
        out = torch::relu(conv_1_2_(torch::cat({up_1_4_(o14), s12, up_1_8_1_2_(o18)}, 1)));
        const torch::Tensor o12 = out_1_2_(out);
        const torch::Tensor o11 = torch::relu(
            conv_1_1_(torch::cat({up_1_2_(o12), s11, up_1_4_1_1_(o14), up_1_8_1_1_(o18)}, 1)));
        SscOutput r;
        // Heads work on [B, 1, C, X, Y]; outputs go to [B, K, X, Y, Z] (the channel axis is
        // height).
        auto [logits, features] = head_1_1_(o11);
        r.logits = logits.permute({0, 1, 3, 4, 2});
        r.features = features.permute({0, 1, 3, 4, 2});
        if (multi_) {
            for (SegHead* head : {&head_1_2_, &head_1_4_, &head_1_8_}) {
                const torch::Tensor& in = head == &head_1_2_ ? o12 : head == &head_1_4_ ? o14 : o18;
                r.aux_logits.push_back((*head)(in).first.permute({0, 1, 3, 4, 2}));
            }
        }
        return r;
    }

    std::shared_ptr<SscBackbone> Copy(const torch::Device& device) const override {
        auto copy = std::make_shared<Lmscnet>(height_, classes_, multi_, width_);
        CopyState(*this, *copy);
        copy->to(device);
        return copy;
    }
    std::string Name() const override { return multi_ ? "lmscnet" : "lmscnet-ss"; }
    std::int64_t FeatureDims() const override { return width_; }

  private:
    // LMSCNet's weights_initializer: Kaiming-uniform weights and zero biases for the 2D
    // convolutions only (the transposed and 3D convolutions keep PyTorch's defaults).
    void InitWeights() {
        torch::NoGradGuard no_grad;
        for (const auto& m : modules(false)) {
            if (auto* conv = m->as<nn::Conv2d>()) {
                nn::init::kaiming_uniform_(conv->weight);
                nn::init::zeros_(conv->bias);
            }
        }
    }

    int height_, classes_;
    bool multi_;
    int width_;
    nn::Conv2d enc1_a_{nullptr}, enc1_b_{nullptr}, enc2_a_{nullptr}, enc2_b_{nullptr},
        enc3_a_{nullptr}, enc3_b_{nullptr}, enc4_a_{nullptr}, enc4_b_{nullptr}, out_1_8_{nullptr},
        conv_1_4_{nullptr}, out_1_4_{nullptr}, conv_1_2_{nullptr}, out_1_2_{nullptr},
        conv_1_1_{nullptr};
    nn::ConvTranspose2d up_1_8_1_2_{nullptr}, up_1_8_1_1_{nullptr}, up_1_8_{nullptr},
        up_1_4_1_1_{nullptr}, up_1_4_{nullptr}, up_1_2_{nullptr};
    SegHead head_1_1_{nullptr}, head_1_2_{nullptr}, head_1_4_{nullptr}, head_1_8_{nullptr};
};

}  // namespace

std::shared_ptr<SscBackbone> MakeLmscnet(int height, int num_classes, bool multi_scale,
                                         int head_width) {
    return std::make_shared<Lmscnet>(height, num_classes, multi_scale, head_width);
}

}  // namespace occ::train
