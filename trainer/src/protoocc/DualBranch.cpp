#include "protoocc/DualBranch.hpp"

#include "occ/core/Error.hpp"
#include "protoocc/Precision.hpp"

namespace occ::train {

namespace nn = torch::nn;
namespace F = torch::nn::functional;

namespace {

nn::Conv3d Conv3(std::int64_t in, std::int64_t out, std::int64_t stride) {
    return nn::Conv3d(nn::Conv3dOptions(in, out, 3).padding(1).stride(stride));
}

// conv3d (+ BN + ReLU), optionally followed by a strided one: the released _make_vox_branch* .
nn::Sequential VoxStage(std::int64_t in, std::int64_t out, bool first_strided, bool then_strided) {
    nn::Sequential s(Conv3(in, out, first_strided ? 2 : 1), nn::BatchNorm3d(out), nn::ReLU());
    if (then_strided) {
        s->push_back(Conv3(out, out, 2));
        s->push_back(nn::BatchNorm3d(out));
        s->push_back(nn::ReLU());
    }
    return s;
}

nn::Sequential UpStage(std::int64_t in, std::int64_t out) {
    return nn::Sequential(nn::Upsample(nn::UpsampleOptions()
                                           .scale_factor(std::vector<double>{2, 2, 2})
                                           .mode(torch::kTrilinear)
                                           .align_corners(true)),
                          Conv3(in, out, 1), nn::BatchNorm3d(out), nn::ReLU());
}

nn::Upsample Up2d() {
    return nn::Upsample(nn::UpsampleOptions()
                            .scale_factor(std::vector<double>{2, 2})
                            .mode(torch::kBilinear)
                            .align_corners(true));
}

// A BEV map at half the scale, upsampled and turned into vox channels x z of a voxel map.
nn::Sequential BevToVoxels(std::int64_t bev, std::int64_t vox, std::int64_t z) {
    return nn::Sequential(Up2d(), nn::Conv2d(nn::Conv2dOptions(bev, vox * z, 3).padding(1)),
                          nn::BatchNorm2d(vox * z), nn::ReLU());
}

nn::Sequential CatConv(std::int64_t in, std::int64_t out) {
    return nn::Sequential(nn::Conv2d(nn::Conv2dOptions(in, out, 3).padding(1).bias(false)),
                          nn::BatchNorm2d(out), nn::ReLU(),
                          nn::Conv2d(nn::Conv2dOptions(out, out, 3).padding(1).bias(false)),
                          nn::BatchNorm2d(out), nn::ReLU());
}

// mmdet's BasicBlock with the released downsample: a 3x3 strided convolution with bias, no norm.
class BevBlockImpl : public nn::Module {
  public:
    BevBlockImpl(std::int64_t in, std::int64_t out, std::int64_t stride) {
        conv1_ = register_module(
            "conv1",
            nn::Conv2d(nn::Conv2dOptions(in, out, 3).stride(stride).padding(1).bias(false)));
        bn1_ = register_module("bn1", nn::BatchNorm2d(out));
        conv2_ = register_module("conv2",
                                 nn::Conv2d(nn::Conv2dOptions(out, out, 3).padding(1).bias(false)));
        bn2_ = register_module("bn2", nn::BatchNorm2d(out));
        downsample_ = register_module(
            "downsample", nn::Conv2d(nn::Conv2dOptions(in, out, 3).stride(stride).padding(1)));
    }
    torch::Tensor forward(const torch::Tensor& x) {
        const torch::Tensor y = bn2_(conv2_(torch::relu(bn1_(conv1_(x)))));
        return torch::relu(y + downsample_(x));
    }

  private:
    nn::Conv2d conv1_{nullptr}, conv2_{nullptr}, downsample_{nullptr};
    nn::BatchNorm2d bn1_{nullptr}, bn2_{nullptr};
};
TORCH_MODULE(BevBlock);

// [B, C*Z, H, W] with channel index c*Z + z (the released .view(B, -1, Z, H, W)) -> [B, C, Z, H,
// W].
torch::Tensor Unfold(const torch::Tensor& bev, std::int64_t z) {
    return bev.view({bev.size(0), -1, z, bev.size(2), bev.size(3)});
}

}  // namespace

ConvNextBlockImpl::ConvNextBlockImpl(std::int64_t dim, std::int64_t kernel) {
    dwconv_ = register_module(
        "dwconv", nn::Conv2d(nn::Conv2dOptions(dim, dim, kernel).padding(kernel / 2).groups(dim)));
    norm_ = register_module("norm", nn::LayerNorm(nn::LayerNormOptions({dim}).eps(1e-6)));
    pwconv1_ = register_module("pwconv1", nn::Linear(dim, 4 * dim));
    nn::Module& grn = *register_module("grn", std::make_shared<nn::Module>());
    gamma_ = grn.register_parameter("gamma", torch::zeros({4 * dim}));
    beta_ = grn.register_parameter("beta", torch::zeros({4 * dim}));
    pwconv2_ = register_module("pwconv2", nn::Linear(4 * dim, dim));
}

torch::Tensor ConvNextBlockImpl::forward(const torch::Tensor& x) {
    torch::Tensor y = dwconv_(x).permute({0, 2, 3, 1});
    y = torch::gelu(pwconv1_(LayerNormInWeightType(norm_, y)));
    const torch::Tensor gx = torch::sqrt(y.pow(2).sum({1, 2}, true) + 1e-6);
    const torch::Tensor nx = gx / (gx.mean(-1, true) + 1e-6);
    y = gamma_ * (nx * y) + beta_ + y;
    return x + pwconv2_(y).permute({0, 3, 1, 2});
}

DualBranchEncoderImpl::DualBranchEncoderImpl(const DualBranchOptions& o) : o_(o) {
    if (o.in_channels < 1 || o.out_channels < 2 || o.z < 4 || o.z % 4 != 0)
        Fail("dual-branch encoder: widths ", o.in_channels, " / ", o.out_channels, " and z ", o.z,
             " (z a multiple of 4)");
    const std::int64_t in = o.in_channels, f2 = o.out_channels / 2, f3 = o.out_channels * 4,
                       f4 = o.out_channels * 8;
    const std::int64_t b1 = 2 * in, b2 = 4 * in, b3 = 8 * in;
    fold_ = register_module("down_sample_for_3d_pooling",
                            nn::Conv2d(nn::Conv2dOptions(in * o.z, b1, 1)));
    nn::Module& backbone = *register_module("bev_encoder_backbone", std::make_shared<nn::Module>());
    nn::Module& layers = *backbone.register_module("layers", std::make_shared<nn::Module>());
    std::int64_t c = b1;
    for (const std::int64_t width : {b1, b2, b3}) {
        nn::Sequential stage;
        stage->push_back(BevBlock(c, width, 2));
        for (int k = 0; k < o.convnext_blocks; ++k)
            stage->push_back(ConvNextBlock(width, o.convnext_kernel));
        bev_stages_.push_back(layers.register_module(std::to_string(bev_stages_.size()), stage));
        c = width;
    }
    vox_first_ = register_module("vox_branch_first", VoxStage(in, f2, false, false));
    vox_first_->push_back(Conv3(f2, f2, 1));
    vox_first_->push_back(nn::BatchNorm3d(f2));
    vox_first_->push_back(nn::ReLU());
    vox1_ = register_module("vox_branch1",
                            nn::Sequential(Conv3(f2, f2, 2), nn::BatchNorm3d(f2), nn::ReLU()));
    vox2_ = register_module("vox_branch2", VoxStage(f2, f3, false, true));
    vox3_ = register_module("vox_branch3", VoxStage(f3, f4, false, true));
    vox4_ = register_module("vox_branch4", VoxStage(f4, f3, false, false));
    up2_ = register_module("vox_up_branch2", UpStage(f3, f2));
    up3_ = register_module("vox_up_branch3", UpStage(f2, f2));
    up_final_ = register_module(
        "vox_up_branch_final",
        nn::Sequential(nn::Conv3d(nn::Conv3dOptions(f2, 2 * o.out_channels, 1)), nn::Softplus(),
                       nn::Conv3d(nn::Conv3dOptions(2 * o.out_channels, o.out_channels, 1))));
    bev_ch1_ = register_module("bev_ch1", BevToVoxels(b3, f3, o.z / 4));
    bev_ch2_ = register_module("bev_ch2", BevToVoxels(b2, f2, o.z / 2));
    bev_ch3_ = register_module("bev_ch3", BevToVoxels(b1, f2, o.z));
    nn::Module& neck = *register_module("bev_encoder_neck", std::make_shared<nn::Module>());
    cat_conv1_ = neck.register_module("cat_conv1", CatConv(b3 + b2, 2 * o.out_channels));
    cat_conv2_ =
        neck.register_module("cat_conv2", CatConv(b1 + 2 * o.out_channels, 2 * o.out_channels));
    neck_up2_ = neck.register_module(
        "up2",
        nn::Sequential(
            Up2d(),
            nn::Conv2d(
                nn::Conv2dOptions(2 * o.out_channels, o.out_channels, 3).padding(1).bias(false)),
            nn::BatchNorm2d(o.out_channels), nn::ReLU(),
            nn::Conv2d(nn::Conv2dOptions(o.out_channels, o.out_channels, 1))));
    nn::Module& voxelize = *register_module("voxelize_module", std::make_shared<nn::Module>());
    voxelize_ = voxelize.register_module(
        "linear", nn::Sequential(nn::Linear(o.out_channels, 2 * o.out_channels), nn::ReLU(),
                                 nn::Linear(2 * o.out_channels, o.z * o.out_channels)));
}

std::vector<torch::Tensor> DualBranchEncoderImpl::Bev(const torch::Tensor& folded) {
    std::vector<torch::Tensor> out;
    torch::Tensor x = fold_(folded);
    for (nn::Sequential& s : bev_stages_) {
        x = s->forward(x);
        out.push_back(x);
    }
    return out;
}

// The released Custom_FPN_LSS: the coarsest map up to the middle one, concatenated and convolved,
// up again, concatenated with the finest, convolved, up x2 and out.
torch::Tensor DualBranchEncoderImpl::BevNeck(const std::vector<torch::Tensor>& bev) {
    const torch::Tensor x1_up =
        F::interpolate(bev[2], F::InterpolateFuncOptions()
                                   .size(std::vector<std::int64_t>{bev[1].size(2), bev[1].size(3)})
                                   .mode(torch::kBilinear)
                                   .align_corners(true));
    torch::Tensor x = cat_conv1_->forward(torch::cat({bev[1], x1_up}, 1));
    x = F::interpolate(x, F::InterpolateFuncOptions()
                              .scale_factor(std::vector<double>{2, 2})
                              .mode(torch::kBilinear)
                              .align_corners(true));
    x = cat_conv2_->forward(torch::cat({bev[0], x}, 1));
    return neck_up2_->forward(x);
}

torch::Tensor DualBranchEncoderImpl::forward(const torch::Tensor& voxels) {
    if (voxels.dim() != 5 || voxels.size(1) != o_.in_channels || voxels.size(4) != o_.z ||
        voxels.size(2) % 8 != 0 || voxels.size(3) % 8 != 0)
        Fail("dual-branch encoder: input ", voxels.sizes(), " is not [B, ", o_.in_channels,
             ", X, Y, ", o_.z, "] with X and Y multiples of 8");
    // The released branches work on [B, C, Z, X, Y].
    const torch::Tensor x = voxels.permute({0, 1, 4, 2, 3}).contiguous();
    const torch::Tensor vox_res = vox_first_->forward(x);
    const torch::Tensor v1 = vox1_->forward(vox_res);
    const torch::Tensor v2 = vox2_->forward(v1);
    torch::Tensor v3 = vox3_->forward(v2);
    v3 = F::interpolate(v3, F::InterpolateFuncOptions()
                                .size(std::vector<std::int64_t>{v2.size(2), v2.size(3), v2.size(4)})
                                .mode(torch::kTrilinear)
                                .align_corners(true));
    v3 = vox4_->forward(v3);
    // Height folded into channels with z outermost (torch.cat(x.unbind(2), 1)).
    const torch::Tensor folded =
        x.permute({0, 2, 1, 3, 4}).reshape({x.size(0), -1, x.size(3), x.size(4)});
    const std::vector<torch::Tensor> bev = Bev(folded);
    v3 = v3 + v2 + Unfold(bev_ch1_->forward(bev[2]), o_.z / 4);
    torch::Tensor up = up2_->forward(v3) + v1 + Unfold(bev_ch2_->forward(bev[1]), o_.z / 2);
    up = up3_->forward(up);
    torch::Tensor raw = up_final_->forward(vox_res + up + Unfold(bev_ch3_->forward(bev[0]), o_.z));
    raw = raw.permute({0, 1, 3, 4, 2});  // [B, out, X, Y, Z]
    // The BEV neck's map lifted to the height by an MLP (channel index z * out + c).
    const torch::Tensor map = BevNeck(bev).permute({0, 2, 3, 1});
    const torch::Tensor lifted = voxelize_->forward(map).reshape(
        {map.size(0), map.size(1), map.size(2), o_.z, o_.out_channels});
    return lifted.permute({0, 4, 1, 2, 3}) + raw;
}

}  // namespace occ::train
