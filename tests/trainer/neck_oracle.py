"""A restatement of ProtoOcc's image neck (trainer/src/protoocc/Neck.hpp), written from its
description in shared/spec/protoocc.md and mmdet's FPN rule: out = conv3x3(lat4(c4) +
nearest_up2(lat5(c5))), 1x1 laterals with bias, no norm, no activation. float64.

argv: WEIGHTS_OUT ORACLE_OUT. Sizes: c4 [2, 24, 6, 10], c5 [2, 40, 3, 5], 16 output channels."""
import sys

import torch
import torch.nn.functional as F


def main(weights_out, oracle_out):
    torch.manual_seed(9)
    lat4 = torch.nn.Conv2d(24, 16, 1).double()
    lat5 = torch.nn.Conv2d(40, 16, 1).double()
    fpn4 = torch.nn.Conv2d(16, 16, 3, padding=1).double()
    weights = {}
    for name, m in (("lateral4", lat4), ("lateral5", lat5), ("fpn4", fpn4)):
        weights[name + ".weight"] = m.weight.detach().clone()
        weights[name + ".bias"] = m.bias.detach().clone()
    torch.save(weights, weights_out)
    c4 = torch.randn(2, 24, 6, 10, dtype=torch.float64, requires_grad=True)
    c5 = torch.randn(2, 40, 3, 5, dtype=torch.float64, requires_grad=True)
    out = fpn4(lat4(c4) + F.interpolate(lat5(c5), scale_factor=2, mode="nearest"))
    (out ** 2).sum().backward()
    torch.save({"c4": c4.detach(), "c5": c5.detach(), "out": out.detach(),
                "grad.c4": c4.grad, "grad.c5": c5.grad, "grad.lateral5.weight": lat5.weight.grad},
               oracle_out)


if __name__ == "__main__":
    main(*sys.argv[1:3])
