// The four image-domain robust objectives as methods: each replaces the CE terms of L_base on
// every head with its per-voxel loss (class-weighted, ignored voxels left out), the scal terms
// kept (shared/spec/losses.md; paper IV-C).
#include "methods/Factories.hpp"

namespace occ::train {

namespace {

// L_base with a per-voxel semantic term, plus delta * sum |theta| in place of weight decay.
class RobustLoss : public LossMethod {
  public:
    RobustLoss(std::string name, VoxelTermLoss::PerElement term, const MethodSetup& setup,
               double l1 = 0.0)
        : LossMethod(name, MakeBaseLoss(std::make_shared<VoxelTermLoss>(name, std::move(term),
                                                                        setup.class_weights),
                                        setup)),
          l1_(l1) {}
    torch::Tensor Regulariser(const SscBackbone& model) override {
        return l1_ > 0 ? l1_ * L1OfParameters(model) : torch::Tensor();
    }
    // ANL and JAL regularise with the L1 term alone (their released recipes set weight decay 0).
    bool ForcesZeroWeightDecay() const override { return l1_ > 0; }

  private:
    double l1_;
};

}  // namespace

std::unique_ptr<Method> MakeAgce(MethodParams params, const MethodSetup& setup) {
    const AgceOptions o = ParseAgce(params);
    return std::make_unique<RobustLoss>(
        "agce",
        [o](const torch::Tensor& z, const torch::Tensor& y) {
            return o.alpha * VoxelNce(z, y) + o.beta * VoxelAgce(z, y, o.a, o.q);
        },
        setup);
}

std::unique_ptr<Method> MakeAnl(MethodParams params, const MethodSetup& setup) {
    const AnlOptions o = ParseAnl(params);
    return std::make_unique<RobustLoss>(
        "anl",
        [o](const torch::Tensor& z, const torch::Tensor& y) {
            return o.alpha * VoxelNce(z, y) + o.beta * VoxelNnce(z, y, o.min_prob);
        },
        setup, o.delta);
}

std::unique_ptr<Method> MakeJal(MethodParams params, const MethodSetup& setup) {
    const JalOptions o = ParseJal(params);
    return std::make_unique<RobustLoss>(
        "jal",
        [o](const torch::Tensor& z, const torch::Tensor& y) {
            return o.alpha * VoxelNce(z, y) + o.beta * VoxelAmse(z, y, o.a);
        },
        setup, o.delta);
}

std::unique_ptr<Method> MakeVbl(MethodParams params, const MethodSetup& setup) {
    const VblOptions o = ParseVbl(params);
    return std::make_unique<RobustLoss>(
        "vbl",
        [o](const torch::Tensor& z, const torch::Tensor& y) {
            return o.alpha * VoxelNce(z, y) + o.beta * VoxelVce(z, y, o.a);
        },
        setup);
}

}  // namespace occ::train
