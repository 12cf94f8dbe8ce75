#include "protoocc/VoxelHead.hpp"

#include "occ/core/Error.hpp"

namespace occ::train {

namespace nn = torch::nn;

VoxelHeadImpl::VoxelHeadImpl(std::int64_t in_channels, std::int64_t features,
                             std::int64_t classes) {
    conv_ =
        register_module("conv", nn::Conv3d(nn::Conv3dOptions(in_channels, features, 3).padding(1)));
    hidden_ = register_module("hidden", nn::Linear(features, 2 * features));
    classifier_ = register_module("classifier", nn::Linear(2 * features, classes));
}

std::pair<torch::Tensor, torch::Tensor> VoxelHeadImpl::forward(const torch::Tensor& voxels) {
    const torch::Tensor features = torch::relu(conv_(voxels));
    const torch::Tensor last = features.permute({0, 2, 3, 4, 1});  // channels last for Linear
    const torch::Tensor logits = classifier_(torch::softplus(hidden_(last)));
    return {logits.permute({0, 4, 1, 2, 3}).contiguous(), features};
}

namespace {

// Lovasz extension's gradient for errors sorted in decreasing order (Alg. 1 of the paper):
// the Jaccard loss of each prefix, differenced.
torch::Tensor LovaszGrad(const torch::Tensor& fg_sorted) {
    const torch::Tensor gts = fg_sorted.sum();
    const torch::Tensor intersection = gts - fg_sorted.cumsum(0);
    const torch::Tensor union_ = gts + (1 - fg_sorted).cumsum(0);
    torch::Tensor jaccard = 1.0 - intersection / union_;
    if (jaccard.size(0) > 1)
        jaccard =
            torch::cat({jaccard.narrow(0, 0, 1), jaccard.narrow(0, 1, jaccard.size(0) - 1) -
                                                     jaccard.narrow(0, 0, jaccard.size(0) - 1)});
    return jaccard;
}

// x moved into [1e-5, 1 - 1e-5) by one step of 1e-5, as the released inverse_sigmoid does.
torch::Tensor Nudge(const torch::Tensor& x) {
    const double eps = 1e-5;
    const double v = x.item<double>();
    if (v >= 1 - eps) return x - eps;
    if (v < eps) return x + eps;
    return x;
}

torch::Tensor AffinityTerm(const torch::Tensor& ratio) { return -torch::log(Nudge(ratio)); }

}  // namespace

torch::Tensor LovaszSoftmax(const torch::Tensor& probs, const torch::Tensor& labels,
                            std::int64_t ignore) {
    const std::int64_t classes = probs.size(1);
    const torch::Tensor flat = probs.permute({0, 2, 3, 4, 1}).reshape({-1, classes});
    const torch::Tensor y = labels.reshape(-1);
    const torch::Tensor keep = (y != ignore).nonzero().squeeze(1);
    const torch::Tensor p = flat.index_select(0, keep);
    const torch::Tensor t = y.index_select(0, keep);
    if (p.size(0) == 0) return probs.sum() * 0.0;
    torch::Tensor total = torch::zeros({}, probs.options());
    int present = 0;
    for (std::int64_t c = 0; c < classes; ++c) {
        const torch::Tensor fg = (t == c).to(probs.scalar_type());
        if (fg.sum().item<double>() == 0) continue;
        const torch::Tensor errors = (fg - p.select(1, c)).abs();
        const auto [sorted, order] = errors.sort(0, /*descending=*/true);
        total = total + torch::dot(sorted, LovaszGrad(fg.index_select(0, order)));
        ++present;
    }
    return present == 0 ? total : total / present;
}

torch::Tensor GeoScalProtoOcc(const torch::Tensor& logits, const torch::Tensor& labels) {
    const double eps = 1e-5;
    const torch::Tensor probs = torch::softmax(logits, 1);
    const torch::Tensor mask = labels != 255;
    const torch::Tensor occupied_p = (1 - probs.select(1, 0)).masked_select(mask);
    const torch::Tensor empty_p = probs.select(1, 0).masked_select(mask);
    const torch::Tensor occupied_t = (labels != 0).masked_select(mask).to(logits.scalar_type());
    const torch::Tensor intersection = (occupied_t * occupied_p).sum();
    const torch::Tensor precision = intersection / (occupied_p.sum() + eps);
    const torch::Tensor recall = intersection / (occupied_t.sum() + eps);
    const torch::Tensor spec = ((1 - occupied_t) * empty_p).sum() / ((1 - occupied_t).sum() + eps);
    return AffinityTerm(precision) + AffinityTerm(recall) + AffinityTerm(spec);
}

torch::Tensor SemScalProtoOcc(const torch::Tensor& logits, const torch::Tensor& labels) {
    const double eps = 1e-5;
    const torch::Tensor probs = torch::softmax(logits, 1);
    const torch::Tensor mask = labels != 255;
    const torch::Tensor target = labels.masked_select(mask);
    torch::Tensor loss = torch::zeros({}, logits.options());
    int count = 0;
    for (std::int64_t c = 0; c + 1 < logits.size(1); ++c) {
        const torch::Tensor p = probs.select(1, c).masked_select(mask);
        const torch::Tensor is_c = (target == c).to(logits.scalar_type());
        if (is_c.sum().item<double>() == 0) continue;
        ++count;
        const torch::Tensor hit = (p * is_c).sum();
        if (p.sum().item<double>() > 0) loss = loss + AffinityTerm(hit / (p.sum() + eps));
        loss = loss + AffinityTerm(hit / (is_c.sum() + eps));
        if ((1 - is_c).sum().item<double>() > 0)
            loss = loss + AffinityTerm(((1 - p) * (1 - is_c)).sum() / ((1 - is_c).sum() + eps));
    }
    if (count == 0) Fail("SemScalProtoOcc: no labelled voxel of classes 0 .. C-2");
    return loss / count;
}

}  // namespace occ::train
