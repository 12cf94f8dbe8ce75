#include "protoocc/QueryLoss.hpp"

#include <algorithm>
#include <cmath>

#include "occ/core/Error.hpp"
#include "protoocc/Matching.hpp"

namespace occ::train {

namespace F = torch::nn::functional;

QueryClassTables MakeQueryClassTables(const std::vector<double>& f, double no_object,
                                      double gamma) {
    if (f.empty() || std::any_of(f.begin(), f.end(), [](double v) { return !(v > 1.0); }))
        Fail("query class tables: every class frequency must exceed 1 (got ", f.size(), " values)");
    const auto k = static_cast<std::int64_t>(f.size());
    const torch::Tensor freq = torch::tensor(f, torch::kDouble);
    const torch::Tensor inv_log = 1.0 / freq.log();
    const torch::Tensor cw =
        torch::cat({inv_log / inv_log[0], torch::full({1}, no_object, torch::kDouble)});
    const torch::Tensor inv = 1.0 / freq;
    const torch::Tensor sw = (inv / inv.min()).pow(gamma);
    TORCH_CHECK(cw.size(0) == k + 1);
    return {cw, sw};
}

const std::vector<double>& SemanticKittiClassFrequencies() {
    static const std::vector<double> f = {
        5.41773033e09, 1.57835390e07, 1.25136000e05, 1.18809000e05, 6.46799000e05,
        8.21951000e05, 2.62978000e05, 2.83696000e05, 2.04750000e05, 6.16887030e07,
        4.50296100e06, 4.48836500e07, 2.26992300e06, 5.68402180e07, 1.57196520e07,
        1.58442623e08, 2.06162300e06, 3.69705220e07, 1.15198800e06, 3.34146000e05};
    return f;
}

SceneClasses MakeSceneClasses(const torch::Tensor& target, const torch::Tensor& sample_weights,
                              torch::ScalarType dtype) {
    if (target.dim() != 4) Fail("query loss: target ", target.sizes(), " is not [B, X, Y, Z]");
    const std::int64_t k = sample_weights.size(0);
    SceneClasses s;
    s.dims = {target.size(1), target.size(2), target.size(3)};
    const torch::Tensor sw = sample_weights.to(target.device(), torch::kDouble);
    for (std::int64_t b = 0; b < target.size(0); ++b) {
        const torch::Tensor t = target[b].reshape({-1});
        const torch::Tensor present = std::get<0>(torch::_unique(t, /*sorted=*/true));
        const torch::Tensor labels = present.masked_select(present < k);
        s.labels.push_back(labels);
        s.masks.push_back((t.unsqueeze(0) == labels.unsqueeze(1)).to(dtype));
        const torch::Tensor labelled = t < k;
        s.weights.push_back(torch::where(labelled, sw.index_select(0, t.clamp_max(k - 1)),
                                         torch::zeros_like(sw[0])));
    }
    return s;
}

torch::Tensor SampleMasks(const torch::Tensor& masks, const torch::Tensor& points,
                          const std::vector<std::int64_t>& dims) {
    const auto norm = [](const torch::Tensor& i, std::int64_t dim) {
        // index / (dim - 1) in [0, 1], then grid_sample's [-1, 1].
        return dim > 1 ? i.to(torch::kDouble) / static_cast<double>(dim - 1) * 2.0 - 1.0
                       : torch::zeros_like(i, torch::kDouble);
    };
    const std::int64_t yz = dims[1] * dims[2];
    const torch::Tensor x = norm(points.div(yz, "floor"), dims[0]);
    const torch::Tensor y = norm(points.div(dims[2], "floor").remainder(dims[1]), dims[1]);
    const torch::Tensor z = norm(points.remainder(dims[2]), dims[2]);
    // grid_sample's last axis is (W, H, D) = (z, y, x) for an input [R, 1, x, y, z].
    const torch::Tensor grid = torch::stack({z, y, x}, -1)
                                   .to(masks.dtype())
                                   .view({points.size(0), points.size(1), 1, 1, 3});
    const torch::Tensor out = F::grid_sample(masks.unsqueeze(1), grid,
                                             F::GridSampleFuncOptions()
                                                 .mode(torch::kBilinear)
                                                 .padding_mode(torch::kZeros)
                                                 .align_corners(true));
    return out.view({points.size(0), points.size(1)});
}

torch::Tensor MatchingCost(const torch::Tensor& classes, const torch::Tensor& mask_points,
                           const torch::Tensor& target_points, const torch::Tensor& labels,
                           const QueryLossOptions& o) {
    const torch::Tensor prob = torch::softmax(classes, -1).index_select(1, labels);
    const auto n = static_cast<double>(mask_points.size(1));
    const torch::Tensor pos = F::softplus(-mask_points);  // BCE against 1
    const torch::Tensor neg = F::softplus(mask_points);   // BCE against 0
    const torch::Tensor bce =
        (pos.matmul(target_points.t()) + neg.matmul((1.0 - target_points).t())) / n;
    const torch::Tensor p = torch::sigmoid(mask_points);
    const torch::Tensor num = 2.0 * p.matmul(target_points.t());
    const torch::Tensor den = p.sum(-1).unsqueeze(1) + target_points.sum(-1).unsqueeze(0);
    const torch::Tensor dice = 1.0 - (num + 1.0) / (den + 1.0);
    return -o.cost_class * prob + o.cost_mask * bce + o.cost_dice * dice;
}

namespace {

// Flat voxel indices drawn without replacement from each row of `weights` [R, V].
torch::Tensor Draw(const torch::Tensor& weights, std::int64_t n) {
    return torch::multinomial(weights, n, /*replacement=*/false);
}

struct Matched {
    std::vector<std::int64_t> sample, query, target;  ///< in (sample, query) order
};

// Hungarian matching of every sample's queries to its classes; fills `labels` [B, Q].
Matched MatchQueries(const QueryOutput& out, const SceneClasses& scene, torch::Tensor& labels,
                     const QueryLossOptions& o) {
    torch::NoGradGuard no_grad;
    Matched m;
    const std::int64_t queries = out.classes.size(1);
    for (std::int64_t b = 0; b < out.classes.size(0); ++b) {
        const torch::Tensor& cls = scene.labels[static_cast<std::size_t>(b)];
        const std::int64_t n = cls.size(0);
        if (n == 0) continue;
        const torch::Tensor& w = scene.weights[static_cast<std::size_t>(b)];
        const std::int64_t points = std::min(o.points, (w > 0).sum().item<std::int64_t>());
        const torch::Tensor idx = Draw(w.unsqueeze(0), points);  // [1, N]
        const torch::Tensor mask_points =
            SampleMasks(out.masks[b].detach(), idx.expand({queries, points}), scene.dims);
        const torch::Tensor target_points =
            scene.masks[static_cast<std::size_t>(b)].index_select(1, idx[0]).to(
                mask_points.dtype());
        const torch::Tensor cost =
            MatchingCost(out.classes[b].detach(), mask_points, target_points, cls, o)
                .to(torch::kCPU, torch::kDouble)
                .contiguous();
        const std::vector<double> c(cost.data_ptr<double>(),
                                    cost.data_ptr<double>() + cost.numel());
        for (const auto& [q, g] :
             SolveAssignment(c, static_cast<int>(queries), static_cast<int>(n))) {
            m.sample.push_back(b);
            m.query.push_back(q);
            m.target.push_back(g);
            labels[b][q] = cls[g].item<std::int64_t>();
        }
    }
    return m;
}

}  // namespace

torch::Tensor SampleLossPoints(const torch::Tensor& masks, const torch::Tensor& weights,
                               std::int64_t n, const std::vector<std::int64_t>& dims,
                               const QueryLossOptions& o) {
    torch::NoGradGuard no_grad;
    const std::int64_t labelled = (weights > 0).sum(1).min().item<std::int64_t>();
    const std::int64_t candidates =
        std::min(labelled, static_cast<std::int64_t>(static_cast<double>(n) * o.oversample));
    const std::int64_t uncertain =
        std::min(candidates, static_cast<std::int64_t>(o.importance * static_cast<double>(n)));
    const torch::Tensor cand = Draw(weights, candidates);
    const torch::Tensor logits = SampleMasks(masks.detach(), cand, dims);
    const torch::Tensor top = std::get<1>((-logits.abs()).topk(uncertain, 1));
    const torch::Tensor picked = cand.gather(1, top);
    if (n == uncertain) return picked;
    return torch::cat({picked, Draw((weights > 0).to(weights.dtype()), n - uncertain)}, 1);
}

QueryTerms QueryGroupLoss(const QueryOutput& out, const SceneClasses& scene,
                          const SemanticLoss& semantic, const torch::Tensor& class_weights,
                          const QueryLossOptions& o) {
    const std::int64_t batch = out.classes.size(0), queries = out.classes.size(1),
                       k1 = out.classes.size(2);
    torch::Tensor labels = torch::full({batch, queries}, k1 - 1, torch::kLong);
    const Matched m = MatchQueries(out, scene, labels, o);
    labels = labels.to(out.classes.device());
    const torch::Tensor cw = class_weights.to(out.classes.device(), out.classes.dtype());
    const torch::Tensor y = labels.reshape({-1});
    const torch::Tensor wy = cw.index_select(0, y);
    const torch::Tensor per = semantic.Term(out.classes.reshape({batch * queries, k1}), y);
    QueryTerms t;
    t.classes = o.class_weight * (per * wy).sum() / wy.sum();
    if (m.query.empty()) {
        t.mask = out.masks.sum() * 0.0;
        t.dice = t.mask;
        return t;
    }
    const auto device = out.masks.device();
    const auto index = [&](const std::vector<std::int64_t>& v) {
        return torch::tensor(v, torch::kLong).to(device);
    };
    const torch::Tensor sample = index(m.sample), query = index(m.query);
    // [R, x, y, z] mask logits of the matched queries; their classes' masks and sampling weights.
    const torch::Tensor rows = out.masks.flatten(0, 1).index_select(0, sample * queries + query);
    std::vector<torch::Tensor> target_rows, weight_rows;
    std::int64_t points = o.points;
    for (std::size_t r = 0; r < m.query.size(); ++r) {
        const auto b = static_cast<std::size_t>(m.sample[r]);
        target_rows.push_back(scene.masks[b][m.target[r]]);
        weight_rows.push_back(scene.weights[b]);
    }
    const torch::Tensor targets = torch::stack(target_rows).to(rows.dtype());
    const torch::Tensor weights = torch::stack(weight_rows);
    points = std::min(points, (weights > 0).sum(1).min().item<std::int64_t>());
    const torch::Tensor pts = SampleLossPoints(rows, weights, points, scene.dims, o);
    const torch::Tensor pred = SampleMasks(rows, pts, scene.dims);
    const torch::Tensor tgt = targets.gather(1, pts);
    const torch::Tensor wr = cw.index_select(0, labels.index({sample, query}));
    const torch::Tensor total = wr.sum();
    const torch::Tensor p = torch::sigmoid(pred);
    const torch::Tensor dice = 1.0 - (2.0 * (p * tgt).sum(1) + 1.0) / (p.sum(1) + tgt.sum(1) + 1.0);
    t.dice = o.dice_weight * (wr * dice).sum() / total;
    t.mask = o.mask_weight *
             F::binary_cross_entropy_with_logits(
                 pred, tgt, F::BinaryCrossEntropyWithLogitsFuncOptions().reduction(torch::kSum)) /
             (total * static_cast<double>(points));
    return t;
}

}  // namespace occ::train
