"""A restatement of ProtoOcc's voxel head and its voxel losses (trainer/src/protoocc/VoxelHead.hpp),
written from shared/spec/protoocc.md and the rules stated there, in float64 (python3-torch).

argv: WEIGHTS_OUT ORACLE_OUT. The head: Conv3d(12 -> 8, 3^3, bias) + ReLU, Linear(8, 16),
Softplus, Linear(16, 20), on voxels [2, 12, 4, 6, 2]. Labels [2, 4, 6, 2] with ignored voxels and
class 19 present (the released sem-scal loop never reaches it)."""
import sys

import torch
import torch.nn.functional as F

EPS = 1e-5


def term(x):
    """-log of x moved into [1e-5, 1 - 1e-5) by one step of 1e-5."""
    v = float(x)
    if v >= 1 - EPS:
        x = x - EPS
    elif v < EPS:
        x = x + EPS
    return -torch.log(x)


def geo_scal(logits, labels):
    p = F.softmax(logits, dim=1)
    m = labels != 255
    occ_p = (1 - p[:, 0])[m]
    emp_p = p[:, 0][m]
    occ_t = (labels[m] != 0).double()
    inter = (occ_t * occ_p).sum()
    return (term(inter / (occ_p.sum() + EPS)) + term(inter / (occ_t.sum() + EPS))
            + term(((1 - occ_t) * emp_p).sum() / ((1 - occ_t).sum() + EPS)))


def sem_scal(logits, labels):
    p_all = F.softmax(logits, dim=1)
    m = labels != 255
    t = labels[m]
    total, count = 0.0, 0
    for c in range(logits.shape[1] - 1):
        p = p_all[:, c][m]
        is_c = (t == c).double()
        if is_c.sum() == 0:
            continue
        count += 1
        hit = (p * is_c).sum()
        if p.sum() > 0:
            total = total + term(hit / (p.sum() + EPS))
        total = total + term(hit / (is_c.sum() + EPS))
        if (1 - is_c).sum() > 0:
            total = total + term(((1 - p) * (1 - is_c)).sum() / ((1 - is_c).sum() + EPS))
    return total / count


def lovasz(probs, labels):
    c_n = probs.shape[1]
    p = probs.permute(0, 2, 3, 4, 1).reshape(-1, c_n)
    y = labels.reshape(-1)
    keep = y != 255
    p, y = p[keep], y[keep]
    losses = []
    for c in range(c_n):
        fg = (y == c).double()
        if fg.sum() == 0:
            continue
        err = (fg - p[:, c]).abs()
        err_sorted, order = torch.sort(err, descending=True)
        g = fg[order]
        inter = g.sum() - g.cumsum(0)
        union = g.sum() + (1 - g).cumsum(0)
        jac = 1 - inter / union
        grad = torch.cat([jac[:1], jac[1:] - jac[:-1]])
        losses.append(torch.dot(err_sorted, grad))
    return sum(losses) / len(losses)


def main(weights_out, oracle_out):
    torch.manual_seed(21)
    conv = torch.nn.Conv3d(12, 8, 3, padding=1).double()
    hidden = torch.nn.Linear(8, 16).double()
    classifier = torch.nn.Linear(16, 20).double()
    weights = {}
    for name, m in (("conv", conv), ("hidden", hidden), ("classifier", classifier)):
        weights[name + ".weight"] = m.weight.detach().clone()
        weights[name + ".bias"] = m.bias.detach().clone()
    torch.save(weights, weights_out)
    x = torch.randn(2, 12, 4, 6, 2, dtype=torch.float64, requires_grad=True)
    feats = F.relu(conv(x))
    logits = classifier(F.softplus(hidden(feats.permute(0, 2, 3, 4, 1)))).permute(0, 4, 1, 2, 3)
    labels = torch.randint(0, 20, (2, 4, 6, 2))
    labels[torch.rand(2, 4, 6, 2) < 0.4] = 0
    labels[torch.rand(2, 4, 6, 2) < 0.15] = 255
    labels[0, 0, 0, 0] = 19
    geo, sem = geo_scal(logits, labels), sem_scal(logits, labels)
    lov = lovasz(F.softmax(logits, dim=1), labels)
    out = {"input": x.detach(), "labels": labels, "logits": logits.detach(),
           "features": feats.detach(), "geo": geo.detach(), "sem": sem.detach(), "lovasz": lov.detach()}
    for name, loss in (("geo", geo), ("sem", sem), ("lovasz", lov)):
        out["grad." + name] = torch.autograd.grad(loss, x, retain_graph=True)[0]
    torch.save(out, oracle_out)


if __name__ == "__main__":
    main(*sys.argv[1:3])
