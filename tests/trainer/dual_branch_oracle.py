"""A restatement of ProtoOcc's dual-branch encoder (trainer/src/protoocc/DualBranch.hpp) from its
description in shared/spec/protoocc.md and the header, float64 (python3-torch). Widths: 6 in,
8 out, z 8, on a 16 x 16 x 8 grid, 2 ConvNeXt-v2 blocks per BEV stage (kernel 7). BatchNorm
statistics and the GRN's gamma and beta randomised; eval and train mode outputs, and gradients in
eval mode. argv: WEIGHTS_OUT ORACLE_OUT."""
import sys

import torch
import torch.nn as nn
import torch.nn.functional as F

IN, OUT, Z = 6, 8, 8
BLOCKS, KERNEL = 2, 7  # ConvNeXt blocks per BEV stage and their kernel
F2, F3, F4 = OUT // 2, OUT * 4, OUT * 8
B1, B2, B3 = 2 * IN, 4 * IN, 8 * IN


class Grn(nn.Module):
    def __init__(self, dim):
        super().__init__()
        self.gamma = nn.Parameter(torch.zeros(dim))
        self.beta = nn.Parameter(torch.zeros(dim))

    def forward(self, x):  # channels last
        gx = torch.sqrt((x ** 2).sum(dim=(1, 2), keepdim=True) + 1e-6)
        return self.gamma * (gx / (gx.mean(dim=-1, keepdim=True) + 1e-6) * x) + self.beta + x


class ConvNext(nn.Module):
    def __init__(self, dim):
        super().__init__()
        self.dwconv = nn.Conv2d(dim, dim, KERNEL, padding=KERNEL // 2, groups=dim)
        self.norm = nn.LayerNorm(dim, eps=1e-6)
        self.pwconv1 = nn.Linear(dim, 4 * dim)
        self.grn = Grn(4 * dim)
        self.pwconv2 = nn.Linear(4 * dim, dim)

    def forward(self, x):
        y = self.dwconv(x).permute(0, 2, 3, 1)
        y = self.pwconv2(self.grn(F.gelu(self.pwconv1(self.norm(y)))))
        return x + y.permute(0, 3, 1, 2)


class BevBlock(nn.Module):
    def __init__(self, cin, cout):
        super().__init__()
        self.conv1 = nn.Conv2d(cin, cout, 3, stride=2, padding=1, bias=False)
        self.bn1 = nn.BatchNorm2d(cout)
        self.conv2 = nn.Conv2d(cout, cout, 3, padding=1, bias=False)
        self.bn2 = nn.BatchNorm2d(cout)
        self.downsample = nn.Conv2d(cin, cout, 3, stride=2, padding=1)

    def forward(self, x):
        return F.relu(self.bn2(self.conv2(F.relu(self.bn1(self.conv1(x))))) + self.downsample(x))


def c3(i, o, s=1):
    return nn.Conv3d(i, o, 3, padding=1, stride=s)


def cbr3(i, o, s=1):
    return [c3(i, o, s), nn.BatchNorm3d(o), nn.ReLU()]


def up3(i, o):
    return nn.Sequential(nn.Upsample(scale_factor=2, mode="trilinear", align_corners=True), *cbr3(i, o))


def bev_to_vox(b, v, z):
    return nn.Sequential(nn.Upsample(scale_factor=2, mode="bilinear", align_corners=True),
                         nn.Conv2d(b, v * z, 3, padding=1), nn.BatchNorm2d(v * z), nn.ReLU())


def cat_conv(i, o):
    return nn.Sequential(nn.Conv2d(i, o, 3, padding=1, bias=False), nn.BatchNorm2d(o), nn.ReLU(),
                         nn.Conv2d(o, o, 3, padding=1, bias=False), nn.BatchNorm2d(o), nn.ReLU())


class Encoder(nn.Module):
    def __init__(self):
        super().__init__()
        self.down_sample_for_3d_pooling = nn.Conv2d(IN * Z, B1, 1)
        self.bev_encoder_backbone = nn.Module()
        stages, c = [], B1
        for w in (B1, B2, B3):
            stages.append(nn.Sequential(BevBlock(c, w), *[ConvNext(w) for _ in range(BLOCKS)]))
            c = w
        self.bev_encoder_backbone.layers = nn.Sequential(*stages)
        self.vox_branch_first = nn.Sequential(*cbr3(IN, F2), *cbr3(F2, F2))
        self.vox_branch1 = nn.Sequential(*cbr3(F2, F2, 2))
        self.vox_branch2 = nn.Sequential(*cbr3(F2, F3), *cbr3(F3, F3, 2))
        self.vox_branch3 = nn.Sequential(*cbr3(F3, F4), *cbr3(F4, F4, 2))
        self.vox_branch4 = nn.Sequential(*cbr3(F4, F3))
        self.vox_up_branch2 = up3(F3, F2)
        self.vox_up_branch3 = up3(F2, F2)
        self.vox_up_branch_final = nn.Sequential(nn.Conv3d(F2, 2 * OUT, 1), nn.Softplus(),
                                                 nn.Conv3d(2 * OUT, OUT, 1))
        self.bev_ch1 = bev_to_vox(B3, F3, Z // 4)
        self.bev_ch2 = bev_to_vox(B2, F2, Z // 2)
        self.bev_ch3 = bev_to_vox(B1, F2, Z)
        self.bev_encoder_neck = nn.Module()
        self.bev_encoder_neck.cat_conv1 = cat_conv(B3 + B2, 2 * OUT)
        self.bev_encoder_neck.cat_conv2 = cat_conv(B1 + 2 * OUT, 2 * OUT)
        self.bev_encoder_neck.up2 = nn.Sequential(
            nn.Upsample(scale_factor=2, mode="bilinear", align_corners=True),
            nn.Conv2d(2 * OUT, OUT, 3, padding=1, bias=False), nn.BatchNorm2d(OUT), nn.ReLU(),
            nn.Conv2d(OUT, OUT, 1))
        self.voxelize_module = nn.Module()
        self.voxelize_module.linear = nn.Sequential(nn.Linear(OUT, 2 * OUT), nn.ReLU(),
                                                    nn.Linear(2 * OUT, Z * OUT))

    def forward(self, voxels):  # [B, C, X, Y, Z]
        x = voxels.permute(0, 1, 4, 2, 3)  # [B, C, Z, X, Y]
        res = self.vox_branch_first(x)
        v1 = self.vox_branch1(res)
        v2 = self.vox_branch2(v1)
        v3 = self.vox_branch4(F.interpolate(self.vox_branch3(v2), size=v2.shape[2:],
                                            mode="trilinear", align_corners=True))
        bev, y = [], self.down_sample_for_3d_pooling(torch.cat(x.unbind(dim=2), 1))
        for stage in self.bev_encoder_backbone.layers:
            y = stage(y)
            bev.append(y)
        b, _, z, h, w = v3.shape
        v3 = v3 + v2 + self.bev_ch1(bev[2]).view(b, -1, z, h, w)
        b, _, z, h, w = v1.shape
        up = self.vox_up_branch2(v3) + v1 + self.bev_ch2(bev[1]).view(b, -1, z, h, w)
        up = self.vox_up_branch3(up)
        b, _, z, h, w = res.shape
        raw = self.vox_up_branch_final(res + up + self.bev_ch3(bev[0]).view(b, -1, z, h, w))
        raw = raw.permute(0, 1, 3, 4, 2)
        n = self.bev_encoder_neck
        x1 = F.interpolate(bev[2], size=bev[1].shape[2:], mode="bilinear", align_corners=True)
        t = n.cat_conv1(torch.cat([bev[1], x1], 1))
        t = F.interpolate(t, scale_factor=2, mode="bilinear", align_corners=True)
        t = n.up2(n.cat_conv2(torch.cat([bev[0], t], 1)))
        lin = self.voxelize_module.linear(t.permute(0, 2, 3, 1))
        bb, hh, ww, _ = lin.shape
        return lin.reshape(bb, hh, ww, Z, -1).permute(0, 4, 1, 2, 3) + raw


def main(weights_out, oracle_out):
    torch.manual_seed(31)
    enc = Encoder().double()
    with torch.no_grad():
        for m in enc.modules():
            if isinstance(m, (nn.BatchNorm2d, nn.BatchNorm3d)):
                m.running_mean.uniform_(-0.2, 0.2)
                m.running_var.uniform_(0.5, 1.5)
                m.weight.uniform_(0.5, 1.5)
                m.bias.uniform_(-0.2, 0.2)
            if isinstance(m, Grn):
                m.gamma.uniform_(-0.5, 0.5)
                m.beta.uniform_(-0.5, 0.5)
    torch.save({k: v.detach().clone() for k, v in enc.state_dict().items()}, weights_out)
    x = torch.randn(2, IN, 16, 16, Z, dtype=torch.float64, requires_grad=True)
    enc.eval()
    out = enc(x)
    (out ** 2).mean().backward()
    grad_w = dict(enc.named_parameters())["bev_encoder_backbone.layers.1.2.grn.gamma"].grad
    enc.train()
    with torch.no_grad():
        train_out = enc(x)
    torch.save({"input": x.detach(), "eval": out.detach(), "train": train_out, "grad.input": x.grad,
                "grad.grn": grad_w}, oracle_out)


if __name__ == "__main__":
    main(*sys.argv[1:3])
