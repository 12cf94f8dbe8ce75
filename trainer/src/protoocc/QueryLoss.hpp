#pragma once

// The losses of ProtoOcc's class queries (shared/spec/protoocc.md; Mask2Former's set loss as the
// released SemanticKITTI decoder configures it): each query is matched to at most one class
// present in the scene (Hungarian, costs class 2, mask BCE 5, dice 5, on points sampled by class
// frequency), then class CE (x2, class-weighted, unmatched queries -> no object) and mask BCE and
// dice (x5 each) on importance-sampled points. The masks are sampled at normalised coordinates
// with aligned corners, so a mask at the voxel features' grid is scored against labels at the
// output grid (twice as fine) without upsampling it.
#include <torch/torch.h>

#include <vector>

#include "Losses.hpp"
#include "protoocc/QueryDecoder.hpp"

namespace occ::train {

struct QueryLossOptions {
    double class_weight = 2.0, mask_weight = 5.0, dice_weight = 5.0;  ///< loss weights
    double cost_class = 2.0, cost_mask = 5.0, cost_dice = 5.0;        ///< matching costs
    std::int64_t points = 12544 * 4;  ///< per mask (at most the scene's labelled voxels)
    double oversample = 3.0;          ///< candidates per point for the importance sampling
    double importance = 0.75;         ///< share of the points taken as the most uncertain
};

/// The per-class constants of the released decoder from class frequencies f_c (20 values):
/// `class_weights` [21] = (1 / ln f_c) / (1 / ln f_0) with `no_object` last; `sample_weights` [20]
/// = (max_c f_c / f_c)^gamma (the released (1 / f_c) / min_c (1 / f_c), raised to gamma). float64.
struct QueryClassTables {
    torch::Tensor class_weights;
    torch::Tensor sample_weights;
};
QueryClassTables MakeQueryClassTables(const std::vector<double>& frequencies,
                                      double no_object = 0.1, double gamma = 0.25);
/// The voxel counts per class that the released decoder hard-codes (SemanticKITTI's training set).
const std::vector<double>& SemanticKittiClassFrequencies();

/// The classes of each sample's target [B, X, Y, Z] (train ids, 255 ignored; empty is a class):
/// per sample the present classes in increasing order, their masks (flattened, 0 / 1 in the
/// logits' dtype) and each voxel's sampling weight (the class's, 0 where ignored).
struct SceneClasses {
    std::vector<torch::Tensor> labels;   ///< [n_b] int64
    std::vector<torch::Tensor> masks;    ///< [n_b, X Y Z]
    std::vector<torch::Tensor> weights;  ///< [X Y Z] float64
    std::vector<std::int64_t> dims;      ///< X, Y, Z
};
SceneClasses MakeSceneClasses(const torch::Tensor& target, const torch::Tensor& sample_weights,
                              torch::ScalarType dtype);

/// Mask logits `masks` [R, x, y, z] at the flat voxel indices `points` [R, N] of a grid `dims`
/// (normalised coordinates index / (dim - 1), trilinear, aligned corners): [R, N].
torch::Tensor SampleMasks(const torch::Tensor& masks, const torch::Tensor& points,
                          const std::vector<std::int64_t>& dims);

/// The matching cost [Q, n]: cost_class (-softmax(classes)[label]) + cost_mask (mean BCE of the
/// mask logits against the class's mask over the points) + cost_dice (1 - (2 p.t + 1) / (sum p +
/// sum t + 1), p = sigmoid). classes [Q, K + 1], mask_points [Q, N], target_points [n, N].
torch::Tensor MatchingCost(const torch::Tensor& classes, const torch::Tensor& mask_points,
                           const torch::Tensor& target_points, const torch::Tensor& labels,
                           const QueryLossOptions& options);

/// The loss points of matched masks `masks` [R, x, y, z] (flat indices [R, n] into the grid
/// `dims`), each row drawn from its scene's voxel weights `weights` [R, X Y Z] as released: the
/// `importance` share of n is the most uncertain (smallest |logit|) among oversample x n
/// candidates drawn by the weights without replacement, the rest drawn uniformly over the
/// labelled voxels (weight > 0). Candidates are capped at the fewest labelled voxels of a row.
torch::Tensor SampleLossPoints(const torch::Tensor& masks, const torch::Tensor& weights,
                               std::int64_t n, const std::vector<std::int64_t>& dims,
                               const QueryLossOptions& options);

/// One group's three terms, already weighted (class_weight x, mask_weight x, dice_weight x).
struct QueryTerms {
    torch::Tensor classes, mask, dice;
};
/// The set loss of a decoder output (one group of queries) against the scene. `semantic`'s
/// per-element term replaces CE on the class logits (the methods' robust losses), reduced as
/// sum_q w_{y_q} l_q / sum_q w_{y_q} with `class_weights` [21]. Mask BCE: summed over the points of
/// every matched query / (sum of their class weights x points); dice: sum_q w_q dice_q / sum_q w_q
/// (the released reductions). Random draws from torch's default generator.
QueryTerms QueryGroupLoss(const QueryOutput& out, const SceneClasses& scene,
                          const SemanticLoss& semantic, const torch::Tensor& class_weights,
                          const QueryLossOptions& options);

}  // namespace occ::train
