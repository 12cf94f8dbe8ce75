// The SSC losses against the reference values of shared/spec/losses.md.
#include <gtest/gtest.h>

#include <cmath>

#include "Losses.hpp"

namespace occ::train {
namespace {

// The spec's toy case: 5 voxels, K = 3, as logits [1, 3, 5] and targets [1, 5].
std::pair<torch::Tensor, torch::Tensor> Toy() {
    const torch::Tensor z =
        torch::tensor({2.0, .1, -1.0, .2, 1.5, .3, -.5, 0.0, 2.2, 1.0, 1.0, 1.0, .3, -.2, .1},
                      torch::kFloat)
            .reshape({5, 3})
            .t()
            .unsqueeze(0);
    const torch::Tensor y = torch::tensor({0, 1, 2, 255, 0}, torch::kLong).unsqueeze(0);
    return {z.contiguous(), y};
}

TEST(Losses, ReferenceValues) {
    auto [z, y] = Toy();
    EXPECT_NEAR(GeoScalLoss(z, y).item<double>(), 0.9502787007, 1e-6);
    EXPECT_NEAR(SemScalLoss(z, y).item<double>(), 0.9432598821, 1e-6);
    const WeightedCrossEntropy ce(torch::tensor({1.0f, 2.0f, 3.0f}));
    EXPECT_NEAR(ce(z, y).item<double>(), 0.3522988943, 1e-6);
    // Unweighted CE on the single-voxel case of the spec: z = [2, -1, 0.5, 0], y = 2.
    const torch::Tensor z1 = torch::tensor({2.0f, -1.0f, 0.5f, 0.0f}).reshape({1, 4});
    EXPECT_NEAR(WeightedCrossEntropy()(z1, torch::tensor({2}, torch::kLong)).item<double>(),
                1.8423495824, 1e-6);
}

TEST(Losses, ClassWeightsAndGuards) {
    std::array<std::int64_t, 20> counts{};
    counts[0] = 5417730330;
    counts[1] = 15783539;
    const torch::Tensor w = ClassWeights(counts);
    EXPECT_NEAR(w[0].item<double>(), 1.0 / std::log(5417730330.0 + 0.001), 1e-7);
    EXPECT_NEAR(w[1].item<double>(), 1.0 / std::log(15783539.0 + 0.001), 1e-7);
    EXPECT_EQ(w[5].item<double>(), 0.0);  // absent class
    // Only ignored voxels: the scal losses are 0, not NaN.
    const torch::Tensor z = torch::randn({1, 3, 4});
    const torch::Tensor y = torch::full({1, 4}, 255, torch::kLong);
    EXPECT_EQ(GeoScalLoss(z, y).item<double>(), 0.0);
    EXPECT_EQ(SemScalLoss(z, y).item<double>(), 0.0);
}

TEST(Losses, BaseLossAddsItsTerms) {
    auto [z, y] = Toy();
    BaseLoss base{std::make_shared<WeightedCrossEntropy>(), true, true};
    const double want = WeightedCrossEntropy()(z, y).item<double>() + 0.9432598821 + 0.9502787007;
    EXPECT_NEAR(base(z, y).item<double>(), want, 1e-5);
    // LMSCNet's compute_loss averages the heads' CE terms: (CE(z) + CE(2z)) / 2.
    BaseLoss ms{std::make_shared<WeightedCrossEntropy>(), false, false};
    const WeightedCrossEntropy ce;
    EXPECT_NEAR(ms(z, y, {2 * z}, {y}).item<double>(),
                (ce(z, y).item<double>() + ce(2 * z, y).item<double>()) / 2, 1e-6);
    // loss.ce_weight (ProtoOcc's 10) multiplies the semantic term alone, not the scal terms.
    BaseLoss ten{std::make_shared<WeightedCrossEntropy>(), true, true, 10.0};
    EXPECT_NEAR(ten(z, y).item<double>(),
                10 * WeightedCrossEntropy()(z, y).item<double>() + 0.9432598821 + 0.9502787007,
                1e-4);
    BaseLoss ten_ms{std::make_shared<WeightedCrossEntropy>(), false, false, 10.0};
    EXPECT_NEAR(ten_ms(z, y, {2 * z}, {y}).item<double>(),
                10 * (ce(z, y).item<double>() + ce(2 * z, y).item<double>()) / 2, 1e-5);
}

}  // namespace
}  // namespace occ::train
