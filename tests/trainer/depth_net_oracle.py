"""A restatement of ProtoOcc's camera-aware depth net (trainer/src/protoocc/DepthNet.hpp) from its
description (shared/spec/protoocc.md and the header), float64, eval mode (the ASPP's dropout off,
BatchNorm statistics randomised). Also the 33 camera numbers from the matrices.

argv: WEIGHTS_OUT ORACLE_OUT. Sizes: features [2, 16, 6, 10], mid 8, context 6, 10 depth bins."""
import sys

import torch
import torch.nn as nn
import torch.nn.functional as F

IN, MID, CTX, D, CAM = 16, 8, 6, 10, 33


def basic_block():
    return nn.ModuleDict({"conv1": nn.Conv2d(MID, MID, 3, padding=1, bias=False),
                          "bn1": nn.BatchNorm2d(MID),
                          "conv2": nn.Conv2d(MID, MID, 3, padding=1, bias=False),
                          "bn2": nn.BatchNorm2d(MID)})


def aspp():
    m = nn.ModuleDict()
    for i, dil in enumerate((1, 6, 12, 18)):
        k = 1 if i == 0 else 3
        m[f"aspp{i + 1}"] = nn.ModuleDict({
            "atrous_conv": nn.Conv2d(MID, MID, k, padding=0 if i == 0 else dil, dilation=dil,
                                     bias=False),
            "bn": nn.BatchNorm2d(MID)})
    m["global_avg_pool"] = nn.Sequential(nn.AdaptiveAvgPool2d(1), nn.Conv2d(MID, MID, 1, bias=False),
                                         nn.BatchNorm2d(MID), nn.ReLU())
    m["conv1"] = nn.Conv2d(5 * MID, MID, 1, bias=False)
    m["bn1"] = nn.BatchNorm2d(MID)
    return m


def build():
    net = nn.ModuleDict()
    net["reduce_conv"] = nn.Sequential(nn.Conv2d(IN, MID, 3, padding=1), nn.BatchNorm2d(MID), nn.ReLU())
    net["context_conv"] = nn.Conv2d(MID, CTX, 1)
    net["bn"] = nn.BatchNorm1d(CAM)
    for name in ("depth", "context"):
        net[name + "_mlp"] = nn.ModuleDict({"fc1": nn.Linear(CAM, MID), "fc2": nn.Linear(MID, MID)})
        net[name + "_se"] = nn.ModuleDict({"conv_reduce": nn.Conv2d(MID, MID, 1),
                                           "conv_expand": nn.Conv2d(MID, MID, 1)})
    net["depth_conv"] = nn.ModuleDict({"0": basic_block(), "1": basic_block(), "2": basic_block(),
                                       "3": aspp(), "5": nn.Conv2d(MID, D, 1)})
    return net


def gate(net, name, x, cam):
    mlp, se = net[name + "_mlp"], net[name + "_se"]
    s = mlp["fc2"](F.relu(mlp["fc1"](cam)))[..., None, None]
    return x * torch.sigmoid(se["conv_expand"](F.relu(se["conv_reduce"](s))))


def forward(net, feats, mlp_input):
    cam = net["bn"](mlp_input)
    x = net["reduce_conv"](feats)
    context = net["context_conv"](gate(net, "context", x, cam))
    d = gate(net, "depth", x, cam)
    for i in "012":
        b = net["depth_conv"][i]
        d = F.relu(b["bn2"](b["conv2"](F.relu(b["bn1"](b["conv1"](d))))) + d)
    a = net["depth_conv"]["3"]
    parts = [F.relu(a[f"aspp{i}"]["bn"](a[f"aspp{i}"]["atrous_conv"](d))) for i in range(1, 5)]
    pooled = a["global_avg_pool"](d)
    parts.append(F.interpolate(pooled, size=d.shape[2:], mode="bilinear", align_corners=True))
    d = F.relu(a["bn1"](a["conv1"](torch.cat(parts, 1))))
    d = net["depth_conv"]["5"](d)
    return torch.cat([d, context], 1)


def camera_numbers(p2, tr, post_rot, post_tran, bda):
    c2l = torch.linalg.inv(tr)
    rows = []
    for b in range(p2.shape[0]):
        P, R, t, A = p2[b], post_rot[b], post_tran[b], bda[b]
        v = [P[0, 0], P[1, 1], P[0, 2], P[1, 2], P[0, 3], P[1, 3], P[2, 3],
             R[0, 0], R[0, 1], t[0], R[1, 0], R[1, 1], t[1],
             A[0, 0], A[0, 1], A[1, 0], A[1, 1], A[2, 2], A[0, 3], A[1, 3], A[2, 3]]
        v += list(c2l[b, :3, :4].reshape(-1))
        rows.append(torch.stack(v))
    return torch.stack(rows)


def main(weights_out, oracle_out):
    torch.manual_seed(17)
    net = build().double()
    with torch.no_grad():
        for m in net.modules():
            if isinstance(m, (nn.BatchNorm1d, nn.BatchNorm2d)):
                m.running_mean.uniform_(-0.3, 0.3)
                m.running_var.uniform_(0.5, 1.5)
                m.weight.uniform_(0.5, 1.5)
                m.bias.uniform_(-0.3, 0.3)
    net.eval()
    torch.save({k: v.detach().clone() for k, v in net.state_dict().items()}, weights_out)
    p2 = torch.randn(2, 3, 4, dtype=torch.float64) * 10
    tr = torch.eye(4, dtype=torch.float64).repeat(2, 1, 1)
    tr[:, :3, :3] = torch.linalg.qr(torch.randn(2, 3, 3, dtype=torch.float64))[0]
    tr[:, :3, 3] = torch.randn(2, 3, dtype=torch.float64)
    post_rot = torch.randn(2, 3, 3, dtype=torch.float64)
    post_tran = torch.randn(2, 3, dtype=torch.float64)
    bda = torch.randn(2, 4, 4, dtype=torch.float64)
    mlp_input = camera_numbers(p2, tr, post_rot, post_tran, bda).requires_grad_()
    feats = torch.randn(2, IN, 6, 10, dtype=torch.float64, requires_grad=True)
    out = forward(net, feats, mlp_input)
    (out ** 2).sum().backward()
    grad_w = dict(net.named_parameters())["depth_conv.3.aspp3.atrous_conv.weight"].grad
    # The depth loss on the net's own depth probabilities against bins with holes (-1).
    probs = F.softmax(out[:, :D].detach(), dim=1).requires_grad_()
    bins = torch.randint(-1, D, (2, 6, 10))
    bins[0, 0, :4] = -1
    fg = bins.reshape(-1) >= 0
    flat = probs.permute(0, 2, 3, 1).reshape(-1, D)[fg]
    onehot = F.one_hot(bins.reshape(-1)[fg], D).double()
    depth_loss = F.binary_cross_entropy(flat, onehot, reduction="none").sum() / max(1.0, float(fg.sum()))
    depth_loss.backward()
    torch.save({"depth_probs": probs.detach(), "depth_bins": bins, "depth_loss": depth_loss.detach(),
                "grad.depth_probs": probs.grad, "p2": p2, "tr": tr, "post_rot": post_rot, "post_tran": post_tran, "bda": bda,
                "mlp_input": mlp_input.detach(), "features": feats.detach(), "out": out.detach(),
                "grad.features": feats.grad, "grad.mlp_input": mlp_input.grad,
                "grad.aspp3": grad_w}, oracle_out)


if __name__ == "__main__":
    main(*sys.argv[1:3])
