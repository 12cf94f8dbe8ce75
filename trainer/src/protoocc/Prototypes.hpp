#pragma once

// ProtoOcc's class prototypes (shared/spec/protoocc.md, the prototype query decoder): the
// scene-adaptive ones, class means of the voxel head's features over the voxels it is sure of, and
// the scene-agnostic ones, an exponential moving average of them.
#include <torch/torch.h>

namespace occ::train {

/// [C, F]: row c is the mean of `features` [B, F, X, Y, Z] over the voxels of the whole batch
/// whose argmax of softmax(`logits` [B, C, X, Y, Z]) is c and whose top-1 minus top-2 probability
/// exceeds 0.1 (the released rule keeps a voxel unless 1 - (top1 - top2) >= 0.9); a row of zeros
/// for a class with no such voxel. No gradient flows into `logits`; it does into `features`.
torch::Tensor AdaptivePrototypes(const torch::Tensor& logits, const torch::Tensor& features);

/// The scene-agnostic prototypes after a training step, in place: `bank` [C, F], and `unseen` [C]
/// (1 for a class never assigned, else 0; averaged over the ranks of a multi-process run, where
/// anything below 1 means some rank has seen it; any dtype). A class whose adaptive prototype is
/// not all zeros is set to it the first time, and every such class is then moved to
/// (1 - momentum) bank + momentum adaptive (momentum 0.01 as released). No gradient.
void MovePrototypeBank(torch::Tensor& bank, torch::Tensor& unseen, const torch::Tensor& adaptive,
                       double momentum = 0.01);

}  // namespace occ::train
