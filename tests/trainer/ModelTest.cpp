// LMSCNet: shapes, gradients to every parameter, and the published size (0.35 M parameters).
#include <gtest/gtest.h>

#include "Model.hpp"
#include "TestUtil.hpp"
#include "occ/core/Error.hpp"

namespace occ::train {
namespace {

// Parameters of LMSCNet with grid height f, counted from the architecture (conv: in*out*k*k + out).
std::int64_t ExpectedParameters(std::int64_t f, bool multi) {
    const std::int64_t h2 = f / 2, h4 = f / 4, h8 = f / 8, f15 = f * 3 / 2, f2 = 2 * f,
                       f25 = f * 5 / 2;
    const auto c = [](std::int64_t i, std::int64_t o, std::int64_t k) { return i * o * k * k + o; };
    const auto c3 = [](std::int64_t i, std::int64_t o) { return i * o * 27 + o; };
    const std::int64_t enc = c(f, f, 3) + c(f, f, 3) + c(f, f15, 3) + c(f15, f15, 3) +
                             c(f15, f2, 3) + c(f2, f2, 3) + c(f2, f25, 3) + c(f25, f25, 3);
    const std::int64_t dec = c(f25, h8, 3) + c(h8, h8, 4) + c(h8, h8, 8) + c(h8, h8, 6) +
                             c(f2 + h8, f2, 3) + c(f2, h4, 3) + c(h4, h4, 4) + c(h4, h4, 6) +
                             c(f15 + h4 + h8, f15, 3) + c(f15, h2, 3) + c(h2, h2, 6) +
                             c(f + h2 + h4 + h8, f, 3);
    // The dilated branches' convolutions have no bias (LMSCNet: bias=False); BatchNorm: 2 x 8.
    const std::int64_t head = c3(1, 8) + 3 * (2 * (c3(8, 8) - 8) + 2 * 2 * 8) + c3(8, 20);
    return enc + dec + (multi ? 4 : 1) * head;
}

TEST(Lmscnet, PublishedSizeAtFullResolution) {
    const auto m = MakeLmscnet(32, 20, false);
    EXPECT_EQ(CountParameters(*m), ExpectedParameters(32, false));
    EXPECT_EQ(CountParameters(*m), 348044);  // the original LMSCNet-SS's count
    // LMSCNet-SS is published at 0.35 M parameters.
    EXPECT_NEAR(static_cast<double>(CountParameters(*m)), 0.35e6, 0.01e6);
    EXPECT_EQ(CountParameters(*MakeLmscnet(32, 20, true)), ExpectedParameters(32, true));
}

TEST(Lmscnet, OutputShapesAndGradientsReachEveryParameter) {
    torch::manual_seed(0);
    for (const bool multi : {false, true}) {
        const auto m = MakeLmscnet(8, 20, multi);
        const torch::Tensor input =
            (torch::rand({2, 8, 32, 24}) > 0.8).to(torch::kFloat);  // [B, Z, X, Y]
        const SscOutput out = m->Forward(input);
        EXPECT_EQ(out.logits.sizes(), (std::vector<std::int64_t>{2, 20, 32, 24, 8}));
        EXPECT_EQ(out.features.sizes(), (std::vector<std::int64_t>{2, 8, 32, 24, 8}));
        ASSERT_EQ(out.aux_logits.size(), multi ? 3u : 0u);
        if (multi) {
            EXPECT_EQ(out.aux_logits[0].sizes(), (std::vector<std::int64_t>{2, 20, 16, 12, 4}));
            EXPECT_EQ(out.aux_logits[1].sizes(), (std::vector<std::int64_t>{2, 20, 8, 6, 2}));
            EXPECT_EQ(out.aux_logits[2].sizes(), (std::vector<std::int64_t>{2, 20, 4, 3, 1}));
        }
        torch::Tensor loss = out.logits.square().mean();
        for (const torch::Tensor& a : out.aux_logits) loss = loss + a.square().mean();
        loss.backward();
        for (const auto& p : m->named_parameters(true)) {
            ASSERT_TRUE(p.value().grad().defined()) << p.key();
            EXPECT_GT(p.value().grad().abs().sum().item<double>(), 0.0) << p.key();
        }
    }
}

TEST(Lmscnet, CopyHasTheSameParametersAndIsIndependent) {
    const auto m = MakeLmscnet(8, 20, false);
    const auto c = m->Copy(torch::kCPU);
    const torch::Tensor input = torch::ones({1, 8, 16, 16});
    m->eval();
    c->eval();
    EXPECT_TRUE(torch::equal(m->Forward(input).logits, c->Forward(input).logits));
    {
        torch::NoGradGuard g;
        for (auto& p : c->parameters()) p.add_(1.0);
    }
    EXPECT_FALSE(torch::equal(m->Forward(input).logits, c->Forward(input).logits));
}

// The EMA teacher's update on known values, computed here by hand: every parameter and every
// floating-point buffer (BatchNorm's running mean and variance) moves to d * ema + (1 - d) *
// model; the integer buffers (BatchNorm's num_batches_tracked) take the model's value.
// The heads' 3-D convolutions through oneDNN against LibTorch's own kernels, at batch 1 and a small
// grid, where LibTorch itself takes slow_conv3d / slow_conv_dilated3d: the same logits and the
// same gradient of every parameter, to float rounding.
TEST(Lmscnet, OneDnnHeadsAgreeWithLibTorchsOwnKernels) {
    struct Restore {
        ~Restore() { SetConv3dKernel(Conv3dKernel::kOneDnn); }
    } restore;
    torch::manual_seed(3);
    const auto m = MakeLmscnet(8, 20, false);
    const torch::Tensor input = (torch::rand({1, 8, 32, 24}) > 0.8).to(torch::kFloat);
    const torch::Tensor target = torch::randint(0, 20, {1, 32, 24, 8}, torch::kLong);
    std::vector<std::vector<torch::Tensor>> grads;
    std::vector<torch::Tensor> logits;
    for (const Conv3dKernel k : {Conv3dKernel::kNative, Conv3dKernel::kOneDnn}) {
        SetConv3dKernel(k);
        m->zero_grad();
        const SscOutput out = m->Forward(input);
        torch::nn::functional::cross_entropy(out.logits, target).backward();
        logits.push_back(out.logits.detach().clone());
        std::vector<torch::Tensor> g;
        for (const torch::Tensor& p : m->parameters()) g.push_back(p.grad().clone());
        grads.push_back(g);
    }
    EXPECT_TRUE(torch::allclose(logits[0], logits[1], 1e-4, 1e-5))
        << (logits[0] - logits[1]).abs().max().item<float>();
    ASSERT_EQ(grads[0].size(), grads[1].size());
    for (std::size_t i = 0; i < grads[0].size(); ++i) {
        const double scale = grads[0][i].abs().max().item<double>() + 1e-12;
        EXPECT_LT((grads[0][i] - grads[1][i]).abs().max().item<double>() / scale, 1e-3)
            << "parameter " << i;
    }
    // Not the same tensors by accident: the kernels differ in rounding somewhere.
    EXPECT_GT(logits[0].abs().sum().item<double>(), 0.0);
    EXPECT_EQ(ParseConv3dKernel("onednn"), Conv3dKernel::kOneDnn);
    EXPECT_EQ(ParseConv3dKernel("native"), Conv3dKernel::kNative);
    EXPECT_THROW(ParseConv3dKernel("mkl"), Error);
}

TEST(Ema, AveragesParametersAndBatchNormBuffersWhenAsked) {
    const auto model = MakeLmscnet(8, 20, true);
    const auto ema = model->Copy(torch::kCPU);
    {
        torch::NoGradGuard g;
        for (auto& p : model->parameters()) p.fill_(3.0);
        for (auto& p : ema->parameters()) p.fill_(1.0);
        for (auto& b : model->buffers()) b.fill_(b.is_floating_point() ? 2.0 : 9.0);
        for (auto& b : ema->buffers()) b.fill_(b.is_floating_point() ? 0.0 : 5.0);
    }
    UpdateEma(*ema, *model, 0.75, EmaBuffers::kAverage);
    int params = 0, float_buffers = 0, int_buffers = 0;
    for (const auto& p : ema->named_parameters(true)) {
        EXPECT_TRUE(torch::allclose(p.value(), torch::full_like(p.value(), 1.5))) << p.key();
        ++params;
    }
    for (const auto& b : ema->named_buffers(true)) {
        if (b.value().is_floating_point()) {
            EXPECT_TRUE(torch::allclose(b.value(), torch::full_like(b.value(), 0.5))) << b.key();
            ++float_buffers;
        } else {
            EXPECT_TRUE(torch::equal(b.value(), torch::full_like(b.value(), 9))) << b.key();
            ++int_buffers;
        }
    }
    EXPECT_GT(params, 10);
    EXPECT_GT(float_buffers, 0);  // the heads' BatchNorm running_mean / running_var
    EXPECT_EQ(int_buffers * 2, float_buffers);
    // The model itself is untouched.
    for (const auto& p : model->parameters())
        EXPECT_TRUE(torch::equal(p, torch::full_like(p, 3.0)));
    // d = 1 keeps the teacher; d = 0 makes it the model.
    UpdateEma(*ema, *model, 1.0, EmaBuffers::kAverage);
    for (const auto& p : ema->parameters())
        EXPECT_TRUE(torch::allclose(p, torch::full_like(p, 1.5)));
    UpdateEma(*ema, *model, 0.0, EmaBuffers::kAverage);
    for (const auto& p : ema->parameters()) EXPECT_TRUE(torch::equal(p, torch::full_like(p, 3.0)));
}

TEST(Ema, CopiesTheStudentsBatchNormStatisticsByDefault) {
    // The default since #28: the weights are averaged, BatchNorm's running statistics are the
    // student's (an average would carry the initial running_var of 1 for 1 / (1 - d) steps).
    const auto model = MakeLmscnet(8, 20, false);
    const auto ema = model->Copy(torch::kCPU);
    {
        torch::NoGradGuard g;
        for (auto& p : model->parameters()) p.fill_(3.0);
        for (auto& p : ema->parameters()) p.fill_(1.0);
        for (auto& b : model->buffers()) b.fill_(b.is_floating_point() ? 0.01 : 9.0);
        for (auto& b : ema->buffers()) b.fill_(b.is_floating_point() ? 1.0 : 5.0);
    }
    UpdateEma(*ema, *model, 0.75);
    int float_buffers = 0;
    for (const auto& p : ema->parameters())
        EXPECT_TRUE(torch::allclose(p, torch::full_like(p, 1.5)));
    for (const auto& b : ema->named_buffers(true)) {
        const double want = b.value().is_floating_point() ? 0.01 : 9.0;
        EXPECT_TRUE(torch::allclose(b.value(), torch::full_like(b.value(), want))) << b.key();
        float_buffers += b.value().is_floating_point() ? 1 : 0;
    }
    EXPECT_GT(float_buffers, 0);
    EXPECT_EQ(ParseEmaBuffers("average"), EmaBuffers::kAverage);
    EXPECT_NE(test::ErrorOf([] { ParseEmaBuffers("mean"); }).find("copy or average"),
              std::string::npos);
}

}  // namespace
}  // namespace occ::train
