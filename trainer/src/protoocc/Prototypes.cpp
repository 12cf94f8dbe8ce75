#include "protoocc/Prototypes.hpp"

#include "occ/core/Error.hpp"

namespace occ::train {

torch::Tensor AdaptivePrototypes(const torch::Tensor& logits, const torch::Tensor& features) {
    if (logits.dim() != 5 || features.dim() != 5 || logits.size(0) != features.size(0) ||
        logits.sizes().slice(2) != features.sizes().slice(2))
        Fail("prototypes: logits ", logits.sizes(), " and features ", features.sizes(),
             " do not fit");
    const std::int64_t classes = logits.size(1), dims = features.size(1);
    const torch::Tensor probs = torch::softmax(logits.detach(), 1);
    const auto top2 = probs.topk(2, 1);
    const torch::Tensor top = std::get<0>(top2);
    const torch::Tensor unsure = (1.0 - (top.select(1, 0) - top.select(1, 1))) >= 0.9;
    const torch::Tensor label = probs.argmax(1).masked_fill(unsure, -1).reshape(-1);
    const torch::Tensor f = features.permute({0, 2, 3, 4, 1}).reshape({-1, dims});
    std::vector<torch::Tensor> rows;
    for (std::int64_t c = 0; c < classes; ++c) {
        const torch::Tensor at = (label == c).nonzero().squeeze(1);
        rows.push_back(at.size(0) == 0 ? torch::zeros({dims}, features.options())
                                       : f.index_select(0, at).mean(0));
    }
    return torch::stack(rows);
}

void MovePrototypeBank(torch::Tensor& bank, torch::Tensor& unseen, const torch::Tensor& adaptive,
                       double momentum) {
    torch::NoGradGuard no_grad;
    const torch::Tensor a = adaptive.detach().to(bank.dtype());
    const torch::Tensor present = a.sum(1) != 0;
    // Unseen: 1 (a multi-process run averages the flags, so a class any rank has seen is seen).
    const torch::Tensor never = unseen.to(torch::kDouble) > 0.999;
    const torch::Tensor first = present & never;
    torch::Tensor w = torch::where(first.unsqueeze(1), a, bank);
    w = torch::where(present.unsqueeze(1), w * (1 - momentum) + a * momentum, w);
    bank.copy_(w);
    unseen.copy_((never & ~present).to(unseen.dtype()));
}

}  // namespace occ::train
