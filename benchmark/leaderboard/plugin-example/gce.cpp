// GCE, the generalized cross-entropy of Zhang & Sabuncu (NeurIPS 2018), as an OccNL method
// plugin: L_q(p, y) = (1 - p_y^q) / q in place of the CE terms of L_base on every head, class
// weighted as the in-tree baselines, the scal terms kept. q -> 0 is CE, q = 1 is MAE; the paper's
// default q = 0.7.
#include <torch/torch.h>

#include "methods/Method.hpp"
#include "methods/Plugin.hpp"

namespace {

using namespace occ::train;

void RegisterGce() {
    RegisterMethod(
        "gce", [](MethodParams& p) { p.Number("q", 0.7, 1e-3, 1.0); },
        [](const MethodParams& resolved, const MethodSetup& setup, const SscBackbone&) {
            MethodParams p = resolved;
            const double q = p.Number("q", 0.7, 1e-3, 1.0);
            auto term = [q](const torch::Tensor& z, const torch::Tensor& y) {
                const torch::Tensor p_y = torch::softmax(z, 1).gather(1, y.unsqueeze(1)).squeeze(1);
                return (1.0 - p_y.clamp_min(1e-7).pow(q)) / q;
            };
            auto semantic = std::make_shared<VoxelTermLoss>("gce", term, setup.class_weights);
            return std::unique_ptr<Method>(
                std::make_unique<LossMethod>("gce", MakeBaseLoss(semantic, setup)));
        });
}

}  // namespace

OCCNL_METHOD_PLUGIN("GCE: generalized cross-entropy (Zhang & Sabuncu 2018), q = 0.7", RegisterGce)
