// ProtoOcc's query set loss (issue #30): against a python3-torch + scipy restatement with every
// labelled voxel as a point (no random draw), the released class tables against their formulas,
// and the point sampler's rules.
#include <gtest/gtest.h>

#include <cmath>

#include "TorchOracle.hpp"
#include "occ/core/Error.hpp"
#include "protoocc/QueryLoss.hpp"

namespace occ::train {
namespace {

using test::MaxRelative;

// Every labelled voxel a point: a deterministic loss (the oracle's).
QueryLossOptions AllPoints() {
    QueryLossOptions o;
    o.points = 1 << 20;
    o.oversample = 1.0;
    o.importance = 1.0;
    return o;
}

TEST(QueryLoss, MatchingAndTheThreeTermsWithTheirGradientsEqualTheRestatement) {
    OCCNL_NEEDS(test::HaveTorchvision(), "python3-torch and scipy are needed (scripts/setup.sh)");
    test::TempDir d;
    const auto oracle = test::Oracle(d, "query_loss_oracle.py");
    const torch::Tensor classes = oracle.at("classes").clone().requires_grad_();
    const torch::Tensor masks = oracle.at("masks").clone().requires_grad_();
    const torch::Tensor sample_weights = torch::tensor({1.0, 2.0, 3.0, 4.0}, torch::kDouble);
    const SceneClasses scene =
        MakeSceneClasses(oracle.at("target"), sample_weights, torch::kDouble);
    ASSERT_EQ(scene.labels[1].size(0), 3) << "sample 1 lacks class 2";
    const WeightedCrossEntropy ce;
    const QueryTerms t =
        QueryGroupLoss({classes, masks, {}, {}}, scene, ce, oracle.at("weights"), AllPoints());
    EXPECT_LT(MaxRelative(t.classes.detach(), oracle.at("loss.cls")), 1e-12);
    EXPECT_LT(MaxRelative(t.mask.detach(), oracle.at("loss.mask")), 1e-12);
    EXPECT_LT(MaxRelative(t.dice.detach(), oracle.at("loss.dice")), 1e-12);
    (t.classes + t.mask + t.dice).backward();
    EXPECT_LT(MaxRelative(classes.grad(), oracle.at("grad.classes")), 1e-10);
    EXPECT_LT(MaxRelative(masks.grad(), oracle.at("grad.masks")), 1e-10);

    // A method's per-element term replaces CE on the class logits and on nothing else.
    const VoxelTermLoss doubled(
        "2ce", [](const torch::Tensor& z, const torch::Tensor& y) { return 2.0 * VoxelCe(z, y); },
        {});
    const QueryTerms t2 = QueryGroupLoss({classes.detach(), masks.detach(), {}, {}}, scene, doubled,
                                         oracle.at("weights"), AllPoints());
    EXPECT_NEAR(t2.classes.item<double>(), 2.0 * t.classes.item<double>(), 1e-12);
    EXPECT_NEAR(t2.mask.item<double>(), t.mask.item<double>(), 1e-12);
    EXPECT_NEAR(t2.dice.item<double>(), t.dice.item<double>(), 1e-12);
}

TEST(QueryLoss, TheReleasedClassTablesFollowTheirFormulas) {
    const std::vector<double>& f = SemanticKittiClassFrequencies();
    ASSERT_EQ(f.size(), 20u);
    const QueryClassTables t = MakeQueryClassTables(f);
    ASSERT_EQ(t.class_weights.size(0), 21);
    ASSERT_EQ(t.sample_weights.size(0), 20);
    EXPECT_DOUBLE_EQ(t.class_weights[0].item<double>(), 1.0);
    EXPECT_DOUBLE_EQ(t.class_weights[20].item<double>(), 0.1);  // no object
    for (std::size_t c = 0; c < 20; ++c) {
        const auto k = static_cast<std::int64_t>(c);
        // (1 / ln f_c) / (1 / ln f_0) and ((1 / f_c) / min(1 / f))^0.25, empty the most frequent.
        EXPECT_NEAR(t.class_weights[k].item<double>(), std::log(f[0]) / std::log(f[c]), 1e-12);
        EXPECT_NEAR(t.sample_weights[k].item<double>(), std::pow(f[0] / f[c], 0.25), 1e-9);
    }
    EXPECT_THROW(MakeQueryClassTables({5.0, 1.0}), Error);  // ln 1 = 0
}

TEST(QueryLoss, LossPointsAreLabelledTheMostUncertainAndFollowTheWeights) {
    torch::manual_seed(7);
    const std::vector<std::int64_t> dims = {8, 8, 4};  // 256 voxels
    // Voxels 0..63 ignored (weight 0), 64..159 weight 1, 160..255 weight 9.
    torch::Tensor w = torch::zeros({1, 256}, torch::kDouble);
    w.narrow(1, 64, 96).fill_(1.0);
    w.narrow(1, 160, 96).fill_(9.0);
    // Masks at the same grid: the logits are the index's distance from voxel 200.
    const torch::Tensor logits = (torch::arange(256, torch::kDouble) - 200.0).view({1, 8, 8, 4});
    QueryLossOptions o;
    o.oversample = 1000.0;  // every labelled voxel a candidate
    o.importance = 1.0;
    const torch::Tensor top = SampleLossPoints(logits, w, 9, dims, o);
    const torch::Tensor sorted = std::get<0>(top[0].sort());
    EXPECT_TRUE(torch::equal(sorted, torch::arange(196, 205, torch::kLong)))
        << "the 9 smallest |logit|: voxels 196..204, got " << sorted;
    // Random points: never an ignored voxel, no repeat within the random part; weighted candidates
    // favour the weight-9 voxels.
    o.oversample = 1.0;
    o.importance = 0.5;
    double heavy = 0.0;
    for (int draw = 0; draw < 20; ++draw) {
        const torch::Tensor p = SampleLossPoints(logits, w, 40, dims, o)[0];
        ASSERT_EQ(p.size(0), 40);
        EXPECT_GE(p.min().item<std::int64_t>(), 64);
        const torch::Tensor random = p.narrow(0, 20, 20);
        EXPECT_EQ(std::get<0>(torch::_unique(random)).size(0), 20);
        heavy += (p.narrow(0, 0, 20) >= 160).sum().item<double>() / 20.0;
    }
    // Candidates drawn without replacement by weight: most of them from the weight-9 voxels
    // (about 0.9 for a small draw); the uncertain half keeps those near voxel 200.
    EXPECT_GT(heavy / 20.0, 0.8);
}

}  // namespace
}  // namespace occ::train
