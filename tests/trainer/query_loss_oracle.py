"""A restatement of ProtoOcc's query set loss (trainer/src/protoocc/QueryLoss.hpp), written from
shared/spec/protoocc.md and Mask2Former's rule, float64, with every labelled voxel as a point (so
that no draw is random): the mask logits [B, Q, 4, 4, 2] are upsampled trilinearly with aligned
corners to the labels' 8 x 8 x 4 grid (the value grid_sample gives at index / (dim - 1)); per
sample the classes present (empty included, 255 not) are matched to the queries by scipy's
linear_sum_assignment on 2 (-softmax class prob) + 5 (mean BCE) + 5 (dice, +1 smoothing); class CE
with weights [21-like: 5 here], unmatched -> no object, sum w l / sum w; mask BCE summed over
the matched masks' points / (sum of their class weights x points); dice sum w d / sum w; weights
2, 5, 5. argv: UNUSED ORACLE_OUT."""
import sys

import torch
import torch.nn.functional as F
from scipy.optimize import linear_sum_assignment

B, K, Q = 2, 4, 4
SMALL, FULL = (4, 4, 2), (8, 8, 4)
W = torch.tensor([1.0, 0.7, 0.5, 0.9, 0.1], dtype=torch.float64)  # K classes + no object


def main(oracle_out):
    torch.manual_seed(5)
    classes = torch.randn(B, Q, K + 1, dtype=torch.float64, requires_grad=True)
    masks = (torch.randn(B, Q, *SMALL, dtype=torch.float64) * 2).requires_grad_()
    target = torch.randint(0, K, (B, *FULL))
    target[1][target[1] == 2] = 1  # sample 1 has no class 2
    flat = target.view(B, -1)
    flat[:, :10] = 255  # as many ignored voxels in each sample
    up = F.interpolate(masks.view(B * Q, 1, *SMALL), size=FULL, mode="trilinear",
                       align_corners=True).view(B, Q, -1)
    labels = torch.full((B, Q), K, dtype=torch.long)
    rows = []  # (b, q, class)
    for b in range(B):
        lab = flat[b] != 255
        t = flat[b][lab]
        present = torch.unique(t)
        gt = (t[None, :] == present[:, None]).double()
        pred = up[b][:, lab].detach()
        n = gt.shape[1]
        cost_class = -torch.softmax(classes[b].detach(), -1)[:, present]
        pos = F.binary_cross_entropy_with_logits(pred, torch.ones_like(pred), reduction="none")
        neg = F.binary_cross_entropy_with_logits(pred, torch.zeros_like(pred), reduction="none")
        cost_mask = (pos @ gt.T + neg @ (1 - gt).T) / n
        p = pred.sigmoid()
        cost_dice = 1 - (2 * p @ gt.T + 1) / (p.sum(-1)[:, None] + gt.sum(-1)[None, :] + 1)
        cost = 2 * cost_class + 5 * cost_mask + 5 * cost_dice
        qs, gs = linear_sum_assignment(cost.numpy())
        for q, g in sorted(zip(qs.tolist(), gs.tolist())):
            labels[b, q] = present[g]
            rows.append((b, q, int(present[g])))
    loss_cls = 2 * F.cross_entropy(classes.view(-1, K + 1), labels.view(-1), weight=W)
    preds, tgts, ws = [], [], []
    for b, q, c in rows:
        lab = flat[b] != 255
        preds.append(up[b, q][lab])
        tgts.append((flat[b][lab] == c).double())
        ws.append(W[c])
    pr, tg, w = torch.stack(preds), torch.stack(tgts), torch.stack(ws)
    p = pr.sigmoid()
    dice = 1 - (2 * (p * tg).sum(1) + 1) / (p.sum(1) + tg.sum(1) + 1)
    loss_dice = 5 * (w * dice).sum() / w.sum()
    loss_mask = 5 * F.binary_cross_entropy_with_logits(pr, tg, reduction="sum") / (
        w.sum() * pr.shape[1])
    (loss_cls + loss_mask + loss_dice).backward()
    torch.save({"classes": classes.detach(), "masks": masks.detach(), "target": target,
                "weights": W, "labels": labels, "loss.cls": loss_cls.detach(),
                "loss.mask": loss_mask.detach(), "loss.dice": loss_dice.detach(),
                "grad.classes": classes.grad, "grad.masks": masks.grad}, oracle_out)


if __name__ == "__main__":
    main(sys.argv[2])
