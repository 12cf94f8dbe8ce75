#!/usr/bin/env python3
"""Independent python3-torch computation of the trainer's losses (test oracle).

Written from the formulas of shared/spec/losses.md and shared/spec/protocol.md, not from the C++
code. Input (argv[1]), whitespace-separated: N K, then N*K student logits (voxel-major), N*K
teacher logits, N*K similarities, N targets (255 = ignored), K class weights. Output (argv[2]):
one line per loss, "name value g_0 ... g_{N*K-1}", the value and its gradient with respect to the
student logits, in float64.
"""
import sys

import torch

IGNORE = 255


def weighted_mean(per_voxel, y, w):
    keep = y != IGNORE
    wy = w[y[keep]]
    return (per_voxel[keep] * wy).sum() / wy.sum()


def plain_mean(per_voxel, y):
    return per_voxel[y != IGNORE].mean()


def p_true(z, y):
    p = torch.softmax(z, dim=1)
    return p[torch.arange(len(y)), y.clamp(max=z.shape[1] - 1)]


def nce(z, y):
    logp = torch.log_softmax(z, dim=1)
    return -logp[torch.arange(len(y)), y.clamp(max=z.shape[1] - 1)] / (-logp.sum(dim=1))


def agce(z, y, a, q):
    return ((a + 1) ** q - (a + p_true(z, y)) ** q) / q


def nnce(z, y, min_prob=1e-7):
    p = torch.softmax(z, dim=1).clamp(min=min_prob, max=1.0)
    t = -torch.log(torch.tensor(min_prob, dtype=z.dtype)) + torch.log(p)
    return 1 - t[torch.arange(len(y)), y.clamp(max=z.shape[1] - 1)] / t.sum(dim=1)


def amse(z, y, a):
    p = torch.softmax(z, dim=1)
    onehot = torch.zeros_like(p)
    onehot[torch.arange(len(y)), y.clamp(max=z.shape[1] - 1)] = 1
    return ((p - a * onehot) ** 2).sum(dim=1) / z.shape[1]


def vce(z, y, a):
    return -torch.log(a + p_true(z, y))


def ntd(zs, zt, y, tau):
    # FedNTD: gather the K-1 logits other than y, KL(teacher || student) at temperature tau.
    k = zs.shape[1]
    yc = y.clamp(max=k - 1)
    others = torch.stack([torch.tensor([c for c in range(k) if c != int(v)]) for v in yc])
    s = torch.gather(zs, 1, others) / tau
    t = torch.gather(zt.detach(), 1, others) / tau
    q = torch.softmax(t, dim=1)
    return tau * tau * (q * (torch.log_softmax(t, dim=1) - torch.log_softmax(s, dim=1))).sum(dim=1)


def bce_one(x):
    # F.binary_cross_entropy(x, 1) as MonoScene calls it: -max(log x, -100)
    return torch.nn.functional.binary_cross_entropy(x, torch.ones_like(x))


def geo_scal(z, y):
    keep = y != IGNORE
    p = torch.softmax(z, dim=1)[keep]
    yk = y[keep]
    empty = p[:, 0]
    nonempty = 1 - empty
    t = (yk != 0).to(z.dtype)
    inter = (t * nonempty).sum()
    return (bce_one(inter / nonempty.sum()) + bce_one(inter / t.sum())
            + bce_one(((1 - t) * empty).sum() / (1 - t).sum()))


def sem_scal(z, y):
    keep = y != IGNORE
    p_all = torch.softmax(z, dim=1)[keep]
    yk = y[keep]
    loss, count = 0, 0
    for c in range(z.shape[1]):
        p = p_all[:, c]
        t = (yk == c).to(z.dtype)
        if t.sum() > 0:
            count += 1
            nom = (p * t).sum()
            term = 0
            if p.sum() > 0:
                term = term + bce_one(nom / p.sum())
            term = term + bce_one(nom / t.sum())
            if (1 - t).sum() > 0:
                term = term + bce_one(((1 - p) * (1 - t)).sum() / (1 - t).sum())
            loss = loss + term
    return loss / count


def candidates(zt, sim, k):
    pl = torch.zeros_like(zt, dtype=torch.bool)
    for src in (torch.softmax(zt, dim=1), sim):
        top = torch.topk(src, k, dim=1).indices
        for i in range(len(top)):
            pl[i, top[i]] = True
    return pl


def pll(z, pl):
    logp = torch.log_softmax(z, dim=1)
    return -torch.stack([logp[i][pl[i]].mean() for i in range(len(z))])


def nl(z, pl):
    p = torch.softmax(z, dim=1)
    return -torch.stack([torch.log(1 - p[i][~pl[i]]).mean() for i in range(len(z))])


def main():
    vals = open(sys.argv[1]).read().split()
    n, k = int(vals[0]), int(vals[1])
    pos = 2

    def take(count):
        nonlocal pos
        out = [float(v) for v in vals[pos:pos + count]]
        pos += count
        return out

    z0 = torch.tensor(take(n * k), dtype=torch.float64).reshape(n, k)
    zt = torch.tensor(take(n * k), dtype=torch.float64).reshape(n, k)
    sim = torch.tensor(take(n * k), dtype=torch.float64).reshape(n, k)
    y = torch.tensor([int(v) for v in take(n)], dtype=torch.long)
    w = torch.tensor(take(k), dtype=torch.float64)
    pl = candidates(zt, sim, 3)
    losses = {
        "ce": lambda z: weighted_mean(-torch.log_softmax(z, 1)[torch.arange(n), y.clamp(max=k - 1)], y, w),
        "agce": lambda z: weighted_mean(1.0 * nce(z, y) + 4.0 * agce(z, y, 6.0, 1.5), y, w),
        "anl": lambda z: weighted_mean(5.0 * nce(z, y) + 5.0 * nnce(z, y), y, w),
        "jal": lambda z: weighted_mean(1.0 * nce(z, y) + 1.0 * amse(z, y, 30.0), y, w),
        "vbl": lambda z: weighted_mean(1.0 * nce(z, y) + 1.0 * vce(z, y, 0.5), y, w),
        "ntd": lambda z: weighted_mean(ntd(z, zt, y, 3.0), y, w),
        "geo_scal": lambda z: geo_scal(z, y),
        "sem_scal": lambda z: sem_scal(z, y),
        "pll": lambda z: plain_mean(pll(z, pl), y),
        "nl": lambda z: plain_mean(nl(z, pl), y),
        "sntd": lambda z: plain_mean(ntd(z, zt, y, 3.0), y),
    }
    with open(sys.argv[2], "w") as out:
        for name, f in losses.items():
            z = z0.clone().requires_grad_(True)
            value = f(z)
            value.backward()
            grad = " ".join("%.17g" % g for g in z.grad.reshape(-1).tolist())
            out.write("%s %.17g %s\n" % (name, value.item(), grad))


main()
