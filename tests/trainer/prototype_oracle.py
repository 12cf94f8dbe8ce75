"""A restatement of ProtoOcc's prototype rules (trainer/src/protoocc/Prototypes.hpp) from
shared/spec/protoocc.md, float64, voxel by voxel: the adaptive prototype of class c is the mean of
the features of the batch's voxels whose softmax argmax is c with top1 - top2 > 0.1 (kept unless
1 - (top1 - top2) >= 0.9), zeros if none; the agnostic bank is set on a class's first non-zero
prototype and moved by 0.01 after. Three steps of logits [2, 6, 4, 3, 2], features of 5 dims.
argv: ORACLE_OUT."""
import sys

import torch


def adaptive(logits, feats):
    c_n, f_n = logits.shape[1], feats.shape[1]
    p = torch.softmax(logits, dim=1)
    sums = [torch.zeros(f_n, dtype=torch.float64) for _ in range(c_n)]
    counts = [0] * c_n
    b_n, _, xs, ys, zs = logits.shape
    for b in range(b_n):
        for x in range(xs):
            for y in range(ys):
                for z in range(zs):
                    v = p[b, :, x, y, z]
                    top = torch.sort(v, descending=True)[0]
                    if 1.0 - (top[0] - top[1]) >= 0.9:
                        continue
                    c = int(torch.argmax(v))
                    sums[c] = sums[c] + feats[b, :, x, y, z]
                    counts[c] += 1
    return torch.stack([s / n if n else torch.zeros(f_n, dtype=torch.float64)
                        for s, n in zip(sums, counts)])


def main(out_path):
    torch.manual_seed(13)
    bank = torch.zeros(6, 5, dtype=torch.float64)
    assigned = [False] * 6
    out = {}
    for step in range(3):
        logits = torch.randn(2, 6, 4, 3, 2, dtype=torch.float64) * 3
        logits[:, step] -= 50  # class `step` never wins in this step
        feats = torch.randn(2, 5, 4, 3, 2, dtype=torch.float64, requires_grad=True)
        proto = adaptive(logits, feats)
        (proto ** 2).sum().backward()
        for c in range(6):
            if float(proto[c].sum()) != 0:
                if not assigned[c]:
                    bank[c] = proto[c].detach()
                    assigned[c] = True
                bank[c] = bank[c] * 0.99 + proto[c].detach() * 0.01
        out[f"logits{step}"] = logits
        out[f"feats{step}"] = feats.detach()
        out[f"proto{step}"] = proto.detach()
        out[f"grad{step}"] = feats.grad
        out[f"bank{step}"] = bank.clone()
    torch.save(out, out_path)


if __name__ == "__main__":
    main(sys.argv[1])
