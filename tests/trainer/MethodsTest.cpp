// The robust losses and DPR-Occ's pieces: the spec's reference values, an independent
// python3-torch computation (values and gradients), finite differences, and hand cases for the
// K schedule, candidate sets, prototypes, the not-true distillation and the warm-up gate.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "Losses.hpp"
#include "Model.hpp"
#include "eval/PythonOracle.hpp"
#include "methods/Method.hpp"
#include "methods/dpr_occ/CandidateSets.hpp"
#include "methods/dpr_occ/KSchedule.hpp"
#include "methods/dpr_occ/Prototypes.hpp"

namespace occ::train {
namespace {

const auto kF64 = torch::kFloat64;

// The spec's single voxel: z = [2, -1, 0.5, 0], y = 2, as [1, K] (classes on dim 1).
torch::Tensor Z4() { return torch::tensor({2.0, -1.0, 0.5, 0.0}, kF64).reshape({1, 4}); }
torch::Tensor Y4() { return torch::tensor({2}, torch::kLong); }

TEST(VoxelLosses, SpecReferenceValues) {
    const torch::Tensor z = Z4(), y = Y4();
    const auto v = [](const torch::Tensor& t) { return t.item<double>(); };
    EXPECT_NEAR(v(VoxelCe(z, y)), 1.8423495824, 1e-9);
    EXPECT_NEAR(v(VoxelNce(z, y)), 0.2341156852, 1e-9);
    EXPECT_NEAR(v(VoxelAgce(z, y, 0.6, 0.6)), 0.7977387191, 1e-9);
    EXPECT_NEAR(v(VoxelAgce(z, y, 6, 1.5)), 2.1582207162, 1e-9);
    EXPECT_NEAR(v(VoxelAgce(z, y, 1.8, 3)), 4.8134580641, 1e-9);
    EXPECT_NEAR(v(VoxelNnce(z, y, 1e-7)), 0.7477916359, 1e-9);
    EXPECT_NEAR(v(VoxelNnce(z, y, 1e-8)), 0.7481006886, 1e-9);  // JAL's copy of the clamp
    EXPECT_NEAR(v(VoxelAmse(z, y, 30)), 222.7582873647, 1e-8);
    EXPECT_NEAR(v(VoxelAmse(z, y, 5)), 5.9888462336, 1e-9);
    const torch::Tensor zt = torch::tensor({1.0, 0.0, 0.3, -0.5}, kF64).reshape({1, 4});
    EXPECT_NEAR(v(VoxelNtd(z, zt, y, 1.0)), 0.2380472223, 1e-9);
    EXPECT_NEAR(v(VoxelNtd(z, zt, y, 3.0)), 0.3439678673, 1e-9);
    // Float32, as training computes them: the same to float precision.
    EXPECT_NEAR(VoxelNtd(z.to(torch::kFloat), zt.to(torch::kFloat), y, 3.0).item<double>(),
                0.3439678673, 1e-6);
}

TEST(VoxelLosses, VceVariationRatioIsBounded) {
    // l(u) = VCE at p_y = u (K = 2 logits log u, log(1 - u)); v = max |dl/du| / min |dl/du| over
    // u in [0, 1] is (1 + a) / a, where CE's is unbounded.
    for (const double a : {0.5, 1.0, 2.0}) {
        double lo = 1e300, hi = 0;
        for (int i = 0; i <= 100; ++i) {
            const double u0 = std::clamp(i / 100.0, 1e-9, 1 - 1e-9);
            const torch::Tensor u = torch::tensor({u0}, kF64).requires_grad_(true);
            const torch::Tensor z = torch::stack({torch::log(u), torch::log(1 - u)}, 1);
            VoxelVce(z, torch::tensor({0}, torch::kLong), a).sum().backward();
            const double g = std::abs(u.grad().item<double>());
            lo = std::min(lo, g);
            hi = std::max(hi, g);
        }
        EXPECT_NEAR(hi / lo, (1 + a) / a, 1e-6) << a;
    }
}

// A random batch of N voxels, K = 20, a few ignored, in double.
struct Batch {
    std::int64_t n = 48, k = 20;
    torch::Tensor z, zt, sim, y, w;
    Batch() {
        torch::manual_seed(11);
        z = 2 * torch::randn({n, k}, kF64);
        zt = 2 * torch::randn({n, k}, kF64);
        sim = torch::rand({n, k}, kF64) * 2 - 1;
        y = torch::randint(0, k, {n}, torch::kLong);
        y.index_put_({torch::arange(0, n, 7)}, 255);
        y[3] = 0;
        w = torch::rand({k}, kF64) + 0.2;
    }
    // [N, K] -> [1, K, N] (classes on dim 1), [N] -> [1, N].
    static torch::Tensor Vol(const torch::Tensor& t) { return t.t().unsqueeze(0).contiguous(); }
};

// The trainer's loss named as in tests/trainer/loss_oracle.py, on logits [1, K, N].
torch::Tensor OurLoss(const std::string& name, const torch::Tensor& z, const Batch& b) {
    const torch::Tensor y = b.y.unsqueeze(0), zt = Batch::Vol(b.zt);
    const auto weighted = [&](const VoxelTermLoss::PerElement& term) {
        return VoxelTermLoss(name, term, b.w)(z, y);
    };
    using T = const torch::Tensor&;
    if (name == "ce") return WeightedCrossEntropy(b.w)(z, y);
    if (name == "agce")
        return weighted([](T a, T t) { return VoxelNce(a, t) + 4.0 * VoxelAgce(a, t, 6, 1.5); });
    if (name == "anl")
        return weighted(
            [](T a, T t) { return 5.0 * VoxelNce(a, t) + 5.0 * VoxelNnce(a, t, 1e-7); });
    if (name == "jal")
        return weighted([](T a, T t) { return VoxelNce(a, t) + VoxelAmse(a, t, 30); });
    if (name == "vbl")
        return weighted([](T a, T t) { return VoxelNce(a, t) + VoxelVce(a, t, 0.5); });
    if (name == "ntd") return weighted([&](T a, T t) { return VoxelNtd(a, zt, t, 3.0); });
    if (name == "geo_scal") return GeoScalLoss(z, y);
    if (name == "sem_scal") return SemScalLoss(z, y);
    const torch::Tensor pl = dpr::CandidateMask(torch::softmax(zt, 1), Batch::Vol(b.sim), 3);
    if (name == "pll") return dpr::PartialLabelLoss(z, pl, y);
    if (name == "nl") return dpr::NegativeLabelLoss(z, pl, y);
    if (name == "sntd") return WeightedMean(VoxelNtd(z, zt, SafeTarget(y), 3.0), y, {});
    ADD_FAILURE() << "unknown loss " << name;
    return {};
}

std::string Numbers(const torch::Tensor& t) {
    std::ostringstream s;
    s.precision(17);
    const torch::Tensor c = t.contiguous().to(kF64);
    for (std::int64_t i = 0; i < c.numel(); ++i) s << c.data_ptr<double>()[i] << " ";
    return s.str();
}

TEST(Losses, AgreeWithAnIndependentTorchComputation) {
    // python3-torch is installed by scripts/setup.sh: its absence fails the test, never skips it.
    ASSERT_EQ(test::RunPython("-c 'import torch' > /dev/null 2>&1"), 0)
        << "needs /usr/bin/python3 with torch (Debian python3-torch; scripts/setup.sh installs it)";
    const Batch b;
    test::TempDir d;
    test::WriteText(d / "in.txt", std::to_string(b.n) + " " + std::to_string(b.k) + "\n" +
                                      Numbers(b.z) + "\n" + Numbers(b.zt) + "\n" + Numbers(b.sim) +
                                      "\n" + Numbers(b.y) + "\n" + Numbers(b.w) + "\n");
    ASSERT_EQ(test::RunPython(std::string(OCCNL_TESTS_DIR) + "/trainer/loss_oracle.py " +
                              (d / "in.txt").string() + " " + (d / "out.txt").string()),
              0);
    std::ifstream in(d / "out.txt");
    int checked = 0;
    for (std::string line; std::getline(in, line);) {
        std::istringstream s(line);
        std::string name;
        double want = 0;
        s >> name >> want;
        std::vector<double> grad_want(static_cast<std::size_t>(b.n * b.k));
        for (double& g : grad_want) s >> g;
        const torch::Tensor z = Batch::Vol(b.z).requires_grad_(true);
        const torch::Tensor loss = OurLoss(name, z, b);
        loss.backward();
        EXPECT_NEAR(loss.item<double>(), want, 1e-10 * std::max(1.0, std::abs(want))) << name;
        const torch::Tensor g = z.grad()[0].t().contiguous();  // back to [N, K]
        double worst = 0;
        for (std::int64_t i = 0; i < g.numel(); ++i)
            worst = std::max(
                worst, std::abs(g.data_ptr<double>()[i] - grad_want[static_cast<std::size_t>(i)]));
        EXPECT_LT(worst, 1e-10) << name << ": gradient";
        ++checked;
    }
    EXPECT_EQ(checked, 11);
}

TEST(Losses, GradientsMatchFiniteDifferences) {
    const Batch b;
    for (const char* name :
         {"ce", "agce", "anl", "jal", "vbl", "ntd", "geo_scal", "sem_scal", "pll", "nl", "sntd"}) {
        const torch::Tensor z0 = Batch::Vol(b.z);
        const torch::Tensor z = z0.clone().requires_grad_(true);
        OurLoss(name, z, b).backward();
        for (const std::int64_t i : {0, 5, 77, 301, 650, 959}) {
            const double eps = 1e-6;
            torch::Tensor up = z0.clone(), down = z0.clone();
            up.view({-1})[i] += eps;
            down.view({-1})[i] -= eps;
            const double fd =
                (OurLoss(name, up, b).item<double>() - OurLoss(name, down, b).item<double>()) /
                (2 * eps);
            EXPECT_NEAR(z.grad().view({-1})[i].item<double>(), fd, 1e-6) << name << " " << i;
        }
    }
}

TEST(Losses, ScalTermsClampLikeMonoScenesBce) {
    // A batch whose only evaluated voxel is occupied but predicted empty with near certainty
    // (p_occupied = e^-400): recall's -log would be 400; binary_cross_entropy clamps it at 100,
    // precision is 1, specificity has no voxel. The gradient stays finite.
    const torch::Tensor z =
        torch::tensor({200.0, -200.0}, kF64).reshape({1, 2, 1}).requires_grad_(true);
    const torch::Tensor y = torch::tensor({1}, torch::kLong).reshape({1, 1});
    const torch::Tensor geo = GeoScalLoss(z, y);
    EXPECT_NEAR(geo.item<double>(), 100.0, 1e-6);
    geo.backward();
    EXPECT_TRUE(torch::isfinite(z.grad()).all().item<bool>());
}

TEST(DprOcc, KScheduleValues) {
    DprOccOptions o;  // the paper's defaults: E_w 12, K 9 -> 2, gamma 2
    std::vector<int> k;
    for (int e = 13; e <= 20; ++e) k.push_back(dpr::CandidateK(o, e, 1));
    EXPECT_EQ(k, (std::vector<int>{9, 7, 5, 3, 2, 2, 2, 2}));
    o.k_schedule = "fixed";
    o.k_fixed = 5;
    EXPECT_EQ(dpr::CandidateK(o, 13, 1), 5);
    EXPECT_EQ(dpr::CandidateK(o, 20, 1), 5);
    o.k_schedule = "random";
    std::set<int> seen;
    for (int e = 13; e < 213; ++e) {
        const int r = dpr::CandidateK(o, e, 7);
        EXPECT_GE(r, o.k_end);
        EXPECT_LE(r, o.k_start);
        EXPECT_EQ(r, dpr::CandidateK(o, e, 7));  // a pure function of (seed, epoch)
        seen.insert(r);
    }
    EXPECT_EQ(seen.size(), 8u);  // every value of [2, 9] is drawn
}

TEST(DprOcc, UnionAndComplementOnAHandCase) {
    // One voxel, K = 5: teacher top-2 = {0, 3}, similarity top-2 = {3, 4}: PL = {0, 3, 4}.
    const torch::Tensor probs = torch::tensor({0.5, 0.1, 0.05, 0.3, 0.05}, kF64).reshape({1, 5});
    const torch::Tensor sim = torch::tensor({-0.2, 0.1, 0.0, 0.9, 0.8}, kF64).reshape({1, 5});
    const torch::Tensor pl = dpr::CandidateMask(probs, sim, 2);
    EXPECT_TRUE(torch::equal(pl[0], torch::tensor({true, false, false, true, true})));
    EXPECT_TRUE(torch::equal(dpr::CandidateMask(probs, {}, 2)[0],
                             torch::tensor({true, false, false, true, false})));
    EXPECT_TRUE(torch::equal(dpr::CandidateMask({}, sim, 2)[0],
                             torch::tensor({false, false, false, true, true})));
    // L_PLL and L_NL on the hand case: means of -log p over PL and of -log(1 - p) over NL.
    const torch::Tensor z = torch::tensor({1.0, 0.0, -1.0, 2.0, 0.5}, kF64).reshape({1, 5});
    const torch::Tensor p = torch::softmax(z, 1)[0];
    const torch::Tensor y = torch::tensor({1}, torch::kLong);
    const double pll = -(std::log(p[0].item<double>()) + std::log(p[3].item<double>()) +
                         std::log(p[4].item<double>())) /
                       3;
    const double nl = -(std::log(1 - p[1].item<double>()) + std::log(1 - p[2].item<double>())) / 2;
    EXPECT_NEAR(dpr::PartialLabelLoss(z, pl, y).item<double>(), pll, 1e-12);
    EXPECT_NEAR(dpr::NegativeLabelLoss(z, pl, y).item<double>(), nl, 1e-12);
    // An ignored voxel contributes nothing.
    EXPECT_EQ(dpr::PartialLabelLoss(z, pl, torch::tensor({255}, torch::kLong)).item<double>(), 0);
}

TEST(DprOcc, ThePrototypeTopKTakesOnlyClassesThatHaveAPrototype) {
    // One voxel, 5 classes, K = 2: the teacher's top-2 is {3, 4}; only class 0 has a prototype
    // (the others get the similarity -2 of CosineSimilarity). Before #28 the top-2 similarity
    // filled its second slot with the lowest invalid class: PL = {0, 1, 3, 4}.
    const torch::Tensor probs = torch::tensor({0.05, 0.1, 0.05, 0.5, 0.3}, kF64).reshape({1, 5});
    const torch::Tensor sim = torch::tensor({0.3, -2.0, -2.0, -2.0, -2.0}, kF64).reshape({1, 5});
    const torch::Tensor valid = torch::tensor({true, false, false, false, false}).reshape({1, 5});
    EXPECT_TRUE(torch::equal(dpr::CandidateMask(probs, sim, 2, valid)[0],
                             torch::tensor({true, false, false, true, true})));
    // (float32: the CPU selection, whose ties keep the lower class)
    EXPECT_TRUE(
        torch::equal(dpr::CandidateMask(probs.to(torch::kFloat), sim.to(torch::kFloat), 2)[0],
                     torch::tensor({true, true, false, true, true})));  // proto_topk: all
    // Fewer valid classes than K: the prototype source adds those it has, here {0, 2} of K = 3.
    const torch::Tensor sim2 = torch::tensor({0.3, -2.0, 0.1, -2.0, -2.0}, kF64).reshape({1, 5});
    const torch::Tensor valid2 = torch::tensor({true, false, true, false, false}).reshape({1, 5});
    EXPECT_TRUE(torch::equal(dpr::CandidateMask({}, sim2, 3, valid2)[0],
                             torch::tensor({true, false, true, false, false})));
    // Through CosineSimilarity on a [B, F, X, Y, Z] grid, each scene with its own valid classes:
    // no voxel of a scene ever has a class without that scene's prototype, and every voxel has
    // min(K, n_valid) prototype candidates.
    torch::manual_seed(4);
    const torch::Tensor features = torch::randn({2, 3, 4, 2, 2});
    const torch::Tensor protos = torch::randn({2, 6, 3});
    const torch::Tensor v = torch::tensor({true, false, true, false, false, false, false, true,
                                           true, true, false, true})
                                .reshape({2, 6});
    const torch::Tensor s = dpr::CosineSimilarity(features, protos, v);
    for (const int k : {1, 2, 3, 5}) {
        const torch::Tensor pl = dpr::CandidateMask({}, s, k, v);  // [2, 6, 4, 2, 2]
        for (int b = 0; b < 2; ++b) {
            const torch::Tensor invalid = ~v[b];
            EXPECT_FALSE(pl[b].index({invalid}).any().item<bool>()) << k;
            const auto n_valid = v[b].sum().item<std::int64_t>();
            EXPECT_TRUE(torch::equal(
                pl[b].sum(0),
                torch::full({4, 2, 2}, std::min<std::int64_t>(k, n_valid), torch::kLong)))
                << k;
        }
    }
}

TEST(DprOcc, NegativeLearningKeepsItsGradientForASaturatedClass) {
    // log(1 - p_c) in both forms against the double formula where p is not saturated.
    torch::manual_seed(5);
    const torch::Tensor z = 3 * torch::randn({4, 20, 3}, kF64);
    const torch::Tensor want = torch::log1p(-torch::softmax(z, 1));
    EXPECT_TRUE(
        torch::allclose(dpr::LogOneMinusSoftmax(z, dpr::NlForm::kLogSumExp), want, 1e-12, 1e-12));
    EXPECT_TRUE(
        torch::allclose(dpr::LogOneMinusSoftmax(z.to(torch::kFloat), dpr::NlForm::kLogSumExp),
                        want.to(torch::kFloat), 1e-5, 1e-5));
    // A memorised class, float32: z = [30, 0, 0, 0] (p_0 = 1 - 2.8e-13 rounds to 1), PL = {1, 2,
    // 3}, NL = {0}. L_NL = -log(1 - p_0) = 30 - log 3 + log1p(3 e^-30) and dL/dz_0 = p_0 ~ 1; the
    // clamped form stops at -log(1e-6) with no gradient at all.
    const torch::Tensor pl = torch::tensor({false, true, true, true}).reshape({1, 4});
    const torch::Tensor y = torch::tensor({1}, torch::kLong);
    for (const auto form : {dpr::NlForm::kLogSumExp, dpr::NlForm::kClamp}) {
        const torch::Tensor zs = torch::tensor({30.0f, 0.0f, 0.0f, 0.0f}).reshape({1, 4});
        zs.requires_grad_(true);
        const torch::Tensor l = dpr::NegativeLabelLoss(zs, pl, y, form);
        l.backward();
        const double g0 = zs.grad()[0][0].item<double>();
        if (form == dpr::NlForm::kLogSumExp) {
            EXPECT_NEAR(l.item<double>(), 30.0 - std::log(3.0), 1e-5);
            EXPECT_NEAR(g0, 1.0, 1e-6);
        } else {
            // -log(1 - float(1 - 1e-6)) = 13.80 (1 - 1e-6 rounds in float32)
            EXPECT_NEAR(l.item<double>(), -std::log(1e-6), 2e-2);
            EXPECT_EQ(g0, 0.0);
        }
    }
    EXPECT_EQ(dpr::ParseNlForm("clamp"), dpr::NlForm::kClamp);
    EXPECT_NE(test::ErrorOf([] { dpr::ParseNlForm("log"); }).find("logsumexp or clamp"),
              std::string::npos);
}

TEST(DprOcc, TheFusedNegativeLabelKernelAgreesWithTheTensorForm) {
    // The CPU float32 kernel (values and its own backward) against the tensor form in double
    // through autograd, on random logits with saturated voxels, ties and empty NL sets.
    torch::manual_seed(11);
    torch::Tensor z = 4 * torch::randn({2, 20, 5, 3, 2});
    z.index_put_({0, 3, 0}, 40.0);                           // a memorised class (p = 1 in float32)
    z.index_put_({1, torch::indexing::Slice(), 1, 1}, 0.5);  // every class tied
    torch::Tensor pl = torch::rand({2, 20, 5, 3, 2}) < 0.3;
    pl.index_put_({1, torch::indexing::Slice(), 2}, true);  // NL empty: the voxel gives 0
    const torch::Tensor y = torch::randint(0, 20, {2, 5, 3, 2}, torch::kLong);
    const torch::Tensor zf = z.clone().requires_grad_(true);
    const torch::Tensor zd = z.to(kF64).requires_grad_(true);
    const torch::Tensor fused = dpr::NegativeLabelPerVoxel(zf, pl, dpr::NlForm::kLogSumExp);
    const torch::Tensor want = dpr::NegativeLabelPerVoxel(zd, pl, dpr::NlForm::kLogSumExp);
    ASSERT_EQ(fused.sizes(), want.sizes());
    EXPECT_TRUE(torch::allclose(fused.to(kF64), want, 1e-4, 1e-5));
    EXPECT_EQ(fused[1][2].abs().sum().item<double>(), 0.0);
    const torch::Tensor w = torch::rand({2, 5, 3, 2}, kF64);
    (fused.to(kF64) * w).sum().backward();
    (want * w).sum().backward();
    EXPECT_TRUE(torch::allclose(zf.grad().to(kF64), zd.grad(), 1e-4, 1e-6));
    EXPECT_TRUE(torch::isfinite(zf.grad()).all().item<bool>());
}

TEST(DprOcc, KScheduleWithAScaledGamma) {
    // cpu-small: the paper's gamma 2 a epoch at epoch_scale 2 is 1 a epoch: K reaches 2 after 8
    // of the 16 robust epochs, as the paper's after 4 of 8. A quarter step drops K every 4th
    // epoch; an integer gamma keeps the paper's rule exactly.
    DprOccOptions o;
    o.warmup_epochs = 24;
    o.gamma = 1;
    std::vector<int> k;
    for (int e = 25; e <= 40; ++e) k.push_back(dpr::CandidateK(o, e, 1));
    EXPECT_EQ(k, (std::vector<int>{9, 8, 7, 6, 5, 4, 3, 2, 2, 2, 2, 2, 2, 2, 2, 2}));
    o.gamma = 0.25;
    k.clear();
    for (int e = 25; e <= 33; ++e) k.push_back(dpr::CandidateK(o, e, 1));
    EXPECT_EQ(k, (std::vector<int>{9, 9, 9, 9, 8, 8, 8, 8, 7}));
    o.gamma = 2.0 / 3.0;  // 2/3 * 3 must drop exactly 2, not 1.9999
    EXPECT_EQ(dpr::CandidateK(o, 24 + 4, 1), 7);
}

TEST(DprOcc, TheCpuSelectionAgreesWithTorchTopk) {
    // The float32 CPU paths (selection loops) against torch::topk on random scores.
    torch::manual_seed(9);
    const torch::Tensor s = torch::randn({2, 20, 7, 11, 3});
    for (const int k : {1, 2, 5, 9, 20}) {
        const auto idx = std::get<1>(s.topk(k, 1));
        const torch::Tensor want = torch::zeros(s.sizes(), torch::kBool).scatter_(1, idx, true);
        EXPECT_TRUE(torch::equal(dpr::TopKMask(s, k), want)) << k;
        EXPECT_TRUE(torch::equal(dpr::TopKMask(s.to(kF64), k), want)) << k;  // torch's path
    }
    const torch::Tensor p = torch::softmax(s, 1).flatten(2);
    const auto [margin, arg] = dpr::TopTwoMargin(p);
    const auto [top, cls] = p.topk(2, 1);
    EXPECT_TRUE(torch::allclose(margin, top.select(1, 0) - top.select(1, 1)));
    EXPECT_TRUE(torch::equal(arg, cls.select(1, 0)));
    // Ties keep the lower classes.
    const torch::Tensor flat = torch::tensor({0.5f, 1.0f, 1.0f, 1.0f, 0.0f}).reshape({1, 5});
    EXPECT_TRUE(
        torch::equal(dpr::TopKMask(flat, 2)[0], torch::tensor({false, true, true, false, false})));
    EXPECT_EQ(std::get<1>(dpr::TopTwoMargin(flat.unsqueeze(2)))[0][0].item<std::int64_t>(), 1);
}

TEST(DprOcc, SntdRemovesTheNoisyLabel) {
    // Moving the noisy label's logit changes neither the value nor any other gradient, and its
    // own gradient is 0; any other logit does change it.
    const torch::Tensor zt = torch::tensor({1.0, 0.0, 0.3, -0.5}, kF64).reshape({1, 4});
    const torch::Tensor z = Z4().requires_grad_(true);
    const torch::Tensor base = VoxelNtd(z, zt, Y4(), 3.0);
    base.backward();
    EXPECT_EQ(z.grad()[0][2].item<double>(), 0.0);
    torch::Tensor moved = Z4();
    moved[0][2] += 5.0;
    EXPECT_NEAR(VoxelNtd(moved, zt, Y4(), 3.0).item<double>(), base.item<double>(), 1e-12);
    moved = Z4();
    moved[0][1] += 0.5;
    EXPECT_GT(std::abs(VoxelNtd(moved, zt, Y4(), 3.0).item<double>() - base.item<double>()), 1e-4);
}

TEST(DprOcc, ScenePrototypesAgainstALoop) {
    torch::manual_seed(5);
    const std::int64_t b = 2, f = 3, k = 4, n = 30;
    const torch::Tensor feats64 = torch::randn({b, f, n}, kF64);
    const torch::Tensor probs64 = torch::softmax(torch::randn({b, k, n}, kF64) * 2, 1);
    // Float32 takes the CPU selection path, float64 torch's; both against the loop.
    for (const auto& [assign, dtype] :
         std::vector<std::pair<std::string, torch::ScalarType>>{{"argmax", kF64},
                                                                {"margin", kF64},
                                                                {"argmax", torch::kFloat},
                                                                {"margin", torch::kFloat}}) {
        const torch::Tensor feats = feats64.to(dtype), probs = probs64.to(dtype);
        const double tol = dtype == kF64 ? 1e-12 : 1e-5;
        const dpr::ScenePrototypes p = dpr::ComputeScenePrototypes(feats, probs, assign, 0.1);
        EXPECT_TRUE(torch::equal(p.argmax, probs.argmax(1)));
        torch::Tensor sum = torch::zeros({b, k, f}, dtype), cnt = torch::zeros({b, k}, dtype);
        for (std::int64_t s = 0; s < b; ++s) {
            for (std::int64_t v = 0; v < n; ++v) {
                const torch::Tensor pv = probs[s].select(1, v);
                const auto top = pv.topk(2);
                const double margin = (std::get<0>(top)[0] - std::get<0>(top)[1]).item<double>();
                if (assign == "margin" && !(margin > 0.1)) continue;
                const std::int64_t c = std::get<1>(top)[0].item<std::int64_t>();
                sum[s][c] += feats[s].select(1, v);
                cnt[s][c] += 1;
            }
        }
        for (std::int64_t s = 0; s < b; ++s) {
            for (std::int64_t c = 0; c < k; ++c) {
                const double m = cnt[s][c].item<double>();
                EXPECT_EQ(p.scene_present[s][c].item<bool>(), m > 0);
                if (m > 0) {
                    EXPECT_TRUE(torch::allclose(p.scene[s][c], sum[s][c] / m, tol, tol));
                }
            }
        }
        const torch::Tensor bc = cnt.sum(0);
        for (std::int64_t c = 0; c < k; ++c) {
            if (bc[c].item<double>() > 0) {
                EXPECT_TRUE(torch::allclose(p.batch[c], sum.sum(0)[c] / bc[c], tol, tol));
            }
        }
    }
}

TEST(DprOcc, PrototypeBankUpdateAndFusion) {
    dpr::PrototypeBank bank(3, 2, 0.01, torch::kCPU);
    dpr::ScenePrototypes p;
    p.batch = torch::tensor({{1.0, 0.0}, {0.0, 2.0}, {5.0, 5.0}}, torch::kFloat);
    p.batch_present = torch::tensor({true, true, false});
    bank.Update(p);  // first sight initialises
    EXPECT_TRUE(torch::equal(bank.Initialised(), torch::tensor({true, true, false})));
    EXPECT_TRUE(torch::allclose(bank.Table()[0], torch::tensor({1.0f, 0.0f})));
    EXPECT_TRUE(torch::equal(bank.Table()[2], torch::zeros({2})));
    p.batch = torch::tensor({{3.0, 1.0}, {9.0, 9.0}, {4.0, 0.0}}, torch::kFloat);
    p.batch_present = torch::tensor({true, false, true});
    bank.Update(p);  // 0.99 old + 0.01 new for class 0; class 1 untouched; class 2 initialised
    EXPECT_TRUE(torch::allclose(bank.Table()[0], torch::tensor({0.99f + 0.03f, 0.01f})));
    EXPECT_TRUE(torch::allclose(bank.Table()[1], torch::tensor({0.0f, 2.0f})));
    EXPECT_TRUE(torch::allclose(bank.Table()[2], torch::tensor({4.0f, 0.0f})));
    // Fusion for one scene: class 0 in scene and bank (mix), class 1 bank only; a 4th class would
    // be invalid, here class 2 is in the bank only too.
    p.scene = torch::tensor({{{2.0f, 2.0f}, {0.0f, 0.0f}, {0.0f, 0.0f}}});
    p.scene_present = torch::tensor({{true, false, false}});
    const auto [fused, valid] = bank.Fuse(p, 0.5);
    EXPECT_TRUE(torch::allclose(
        fused[0][0], 0.5 * torch::tensor({2.0f, 2.0f}) + 0.5 * torch::tensor({1.02f, 0.01f})));
    EXPECT_TRUE(torch::allclose(fused[0][1], torch::tensor({0.0f, 2.0f})));
    EXPECT_TRUE(valid.all().item<bool>());
    // Similarity: cosines, and -2 for an invalid class.
    const torch::Tensor f = torch::tensor({1.0f, 0.0f}).reshape({1, 2, 1});
    const torch::Tensor protos = torch::tensor({{{3.0f, 0.0f}, {0.0f, 1.0f}, {-1.0f, 0.0f}}});
    const torch::Tensor s = dpr::CosineSimilarity(f, protos, torch::tensor({{true, true, false}}));
    EXPECT_TRUE(torch::allclose(s.reshape({-1}), torch::tensor({1.0f, 0.0f, -2.0f})));
}

// A small model and batch for the method-level tests.
struct Fixture {
    std::shared_ptr<SscBackbone> model = MakeLmscnet(8, 20, false);
    std::shared_ptr<SscBackbone> teacher = model->Copy(torch::kCPU);
    torch::Tensor input, target;
    std::vector<torch::Tensor> aux;
    std::vector<std::int64_t> frames = {0, 1};
    Fixture() {
        torch::manual_seed(3);
        input = (torch::rand({2, 8, 16, 16}) > 0.7).to(torch::kFloat);
        target = torch::randint(0, 20, {2, 16, 16, 8}, torch::kLong);
        target.index_put_({target > 17}, 255);
    }
    StepContext Step(int epoch, const SscOutput& out) const {
        return StepContext(epoch, 0, input, target, aux, frames, out, *teacher);
    }
};

MethodConfig Resolved(const std::string& name, std::map<std::string, std::string> keys = {}) {
    MethodConfig m;
    m.name = name;
    for (const auto& [k, v] : keys) m.params.Set(k, v);
    ResolveMethod(m);
    return m;
}

TEST(DprOcc, RobustTermsOnlyAfterTheWarmUp) {
    Fixture fx;
    const SscOutput out = fx.model->Forward(fx.input);
    const MethodSetup setup;
    for (const std::string warm : {"true", "false"}) {
        auto base = MakeMethod(Resolved("base"), setup, *fx.model);
        auto dpr = MakeMethod(Resolved("dpr-occ", {{"warmup_epochs", "2"}, {"proto_warmup", warm}}),
                              setup, *fx.model);
        TermLog lb, ld;
        const double want = base->Loss(fx.Step(2, out), lb).item<double>();
        EXPECT_EQ(dpr->Loss(fx.Step(1, out), ld).item<double>(), want);
        EXPECT_EQ(dpr->Loss(fx.Step(2, out), ld).item<double>(), want);  // e <= E_w: L_base
        EXPECT_EQ(ld.Means().count("pll"), 0u);
        const torch::Tensor robust = dpr->Loss(fx.Step(3, out), ld);
        const std::map<std::string, double> terms = ld.Means();
        for (const char* t : {"pll", "nl", "sntd", "pl_size", "teacher_agreement", "k"})
            EXPECT_EQ(terms.count(t), 1u) << t;
        EXPECT_NEAR(robust.item<double>(),
                    want + terms.at("pll") + terms.at("nl") + terms.at("sntd"), 1e-4);
        EXPECT_EQ(terms.at("k"), 9.0);
        // The union of two top-9 sets: between 9 and 18 classes.
        EXPECT_GE(terms.at("pl_size"), 9.0);
        EXPECT_LE(terms.at("pl_size"), 18.0);
    }
    // Components: only the listed terms.
    MethodConfig c = Resolved("dpr-occ");
    c.params.SetList("components", {"pll"});
    c.params.Set("warmup_epochs", "0");
    ResolveMethod(c);
    auto only = MakeMethod(c, setup, *fx.model);
    TermLog l;
    only->Loss(fx.Step(1, out), l);
    EXPECT_EQ(l.Means().count("pll"), 1u);
    EXPECT_EQ(l.Means().count("nl"), 0u);
    EXPECT_EQ(l.Means().count("sntd"), 0u);
}

TEST(DprOcc, RobustWeightAndTheLoggedSets) {
    Fixture fx;
    const SscOutput out = fx.model->Forward(fx.input);
    const MethodSetup setup;
    // proto_assign argmax: the random teacher's margins are below 0.1, so with ProtoOcc's rule no
    // class would have a prototype at the first step.
    auto unit =
        MakeMethod(Resolved("dpr-occ", {{"warmup_epochs", "0"}, {"proto_assign", "argmax"}}), setup,
                   *fx.model);
    auto half = MakeMethod(
        Resolved("dpr-occ",
                 {{"warmup_epochs", "0"}, {"proto_assign", "argmax"}, {"robust_weight", "0.5"}}),
        setup, *fx.model);
    auto base = MakeMethod(Resolved("base"), setup, *fx.model);
    TermLog lu, lh, lb;
    const double b = base->Loss(fx.Step(1, out), lb).item<double>();
    const double u = unit->Loss(fx.Step(1, out), lu).item<double>();
    const double h = half->Loss(fx.Step(1, out), lh).item<double>();
    EXPECT_NEAR(h - b, 0.5 * (u - b), 1e-5);
    EXPECT_GT(u - b, 1e-3);
    const std::map<std::string, double> t = lu.Means();
    for (const char* name : {"pl_size", "nl_size", "proto_classes", "bank_classes"})
        EXPECT_EQ(t.count(name), 1u) << name;
    EXPECT_NEAR(t.at("pl_size") + t.at("nl_size"), 20.0, 1e-9);
    // The first step's fused prototypes are the scene's own: the classes the teacher predicts.
    EXPECT_GE(t.at("proto_classes"), 1.0);
    EXPECT_LE(t.at("proto_classes"), 20.0);
}

TEST(DprOcc, TheTeacherForwardLeavesItsStatisticsAlone) {
    Fixture fx;
    const SscOutput out = fx.model->Forward(fx.input);
    auto dpr = MakeMethod(Resolved("dpr-occ", {{"warmup_epochs", "0"}}), {}, *fx.model);
    std::vector<torch::Tensor> before;
    for (const torch::Tensor& b : fx.teacher->buffers()) before.push_back(b.clone());
    TermLog l;
    const torch::Tensor loss = dpr->Loss(fx.Step(1, out), l);
    loss.backward();
    const std::vector<torch::Tensor> after = fx.teacher->buffers();
    for (std::size_t i = 0; i < before.size(); ++i) EXPECT_TRUE(torch::equal(before[i], after[i]));
    for (const torch::Tensor& p : fx.teacher->parameters()) EXPECT_FALSE(p.grad().defined());
    EXPECT_TRUE(fx.teacher->is_training());  // its mode is restored
}

TEST(Methods, EveryMethodGivesAFiniteLossWithGradients) {
    Fixture fx;
    for (const std::string& name : MethodNames()) {
        auto m = MakeMethod(
            Resolved(name, name == "dpr-occ"
                               ? std::map<std::string, std::string>{{"warmup_epochs", "0"}}
                               : std::map<std::string, std::string>{}),
            {}, *fx.model);
        m->OnEpochStart(2, *fx.model);  // SNTD takes its snapshot
        fx.model->zero_grad();
        const SscOutput out = fx.model->Forward(fx.input);
        TermLog l;
        torch::Tensor loss = m->Loss(fx.Step(2, out), l);
        const torch::Tensor reg = m->Regulariser(*fx.model);
        if (reg.defined()) loss = loss + reg;
        EXPECT_TRUE(std::isfinite(loss.item<double>())) << name;
        loss.backward();
        EXPECT_GT(fx.model->parameters()[0].grad().abs().sum().item<double>(), 0) << name;
        EXPECT_EQ(m->ForcesZeroWeightDecay(), name == "anl" || name == "jal") << name;
        if (name == "sntd") {
            EXPECT_EQ(l.Means().count("ntd"), 1u);
        }
    }
}

TEST(MethodConfig, DefaultsRangesAndUnknownKeys) {
    MethodConfig m = Resolved("dpr-occ");
    EXPECT_EQ(m.params.Scalars().at("warmup_epochs"), "12");
    EXPECT_EQ(m.params.Scalars().at("proto_momentum"), "0.01");
    // The fixes of #28 are the defaults, each with the old behaviour one key away.
    EXPECT_EQ(m.params.Scalars().at("proto_topk"), "valid");
    EXPECT_EQ(m.params.Scalars().at("nl_form"), "logsumexp");
    EXPECT_EQ(m.params.Scalars().at("robust_weight"), "1");
    EXPECT_EQ(m.params.Scalars().at("proto_horizon_epochs"), "0");
    EXPECT_EQ(m.params.Scalars().at("gamma"), "2");
    EXPECT_EQ(Resolved("dpr-occ", {{"gamma", "0.5"}}).params.Scalars().at("gamma"), "0.5");
    EXPECT_EQ(m.params.Lists().at("components"), (std::vector<std::string>{"pll", "nl", "sntd"}));
    EXPECT_EQ(Resolved("agce").params.Scalars().at("q"), "1.5");
    const auto error = [](const std::string& name, std::map<std::string, std::string> keys) {
        return test::ErrorOf([&] { Resolved(name, std::move(keys)); });
    };
    EXPECT_NE(error("dpr-occ", {{"k_star", "3"}}).find("unknown key 'k_star' for method dpr-occ"),
              std::string::npos);
    EXPECT_NE(error("dpr-occ", {{"k_schedule", "cosine"}}).find("not one of linear, fixed, random"),
              std::string::npos);
    EXPECT_NE(error("dpr-occ", {{"k_start", "1"}}).find("k_end (2) must not exceed k_start (1)"),
              std::string::npos);
    EXPECT_NE(error("dpr-occ", {{"warmup_epochs", "2.5"}}).find("expected an integer"),
              std::string::npos);
    EXPECT_NE(error("agce", {{"q", "-1"}}).find("outside"), std::string::npos);
    EXPECT_NE(error("sntd", {{"tau", "warm"}}).find("expected a number, got 'warm'"),
              std::string::npos);
    EXPECT_NE(error("gce", {}).find("'gce' is not a known method"), std::string::npos);
    MethodConfig twice = Resolved("dpr-occ");
    twice.params.SetList("components", {"pll", "pll"});
    EXPECT_NE(test::ErrorOf([&] { ResolveMethod(twice); }).find("listed twice"), std::string::npos);
}

}  // namespace
}  // namespace occ::train
