#include "protoocc/Neck.hpp"

#include "occ/core/Error.hpp"

namespace occ::train {

namespace nn = torch::nn;

ImageNeckImpl::ImageNeckImpl(std::int64_t stride16_channels, std::int64_t stride32_channels,
                             std::int64_t out_channels) {
    lateral4_ = register_module("lateral4",
                                nn::Conv2d(nn::Conv2dOptions(stride16_channels, out_channels, 1)));
    lateral5_ = register_module("lateral5",
                                nn::Conv2d(nn::Conv2dOptions(stride32_channels, out_channels, 1)));
    fpn4_ = register_module(
        "fpn4", nn::Conv2d(nn::Conv2dOptions(out_channels, out_channels, 3).padding(1)));
}

torch::Tensor ImageNeckImpl::forward(const torch::Tensor& c4, const torch::Tensor& c5) {
    if (c4.size(2) != 2 * c5.size(2) || c4.size(3) != 2 * c5.size(3))
        Fail("image neck: stride-16 features ", c4.sizes(), " are not twice the stride-32 ones ",
             c5.sizes());
    const torch::Tensor top = torch::nn::functional::interpolate(
        lateral5_(c5), torch::nn::functional::InterpolateFuncOptions()
                           .scale_factor(std::vector<double>{2.0, 2.0})
                           .mode(torch::kNearest));
    return fpn4_(lateral4_(c4) + top);
}

}  // namespace occ::train
