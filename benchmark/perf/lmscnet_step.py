#!/usr/bin/env python3
"""The baseline of bench_train_step: the same LMSCNet single-scale, loss and optimiser step in
PyTorch (Debian's python3-torch). Prints the median seconds per step.
usage: lmscnet_step.py X Y Z BATCH STEPS THREADS"""
import sys
import time

import torch
import torch.nn as nn
import torch.nn.functional as F


class SegHead(nn.Module):
    def __init__(self, planes, classes, dilations):
        super().__init__()
        self.conv0 = nn.Conv3d(1, planes, 3, padding=1)
        self.conv1 = nn.ModuleList([nn.Conv3d(planes, planes, 3, padding=d, dilation=d) for d in dilations])
        self.bn1 = nn.ModuleList([nn.BatchNorm3d(planes) for _ in dilations])
        self.conv2 = nn.ModuleList([nn.Conv3d(planes, planes, 3, padding=d, dilation=d) for d in dilations])
        self.bn2 = nn.ModuleList([nn.BatchNorm3d(planes) for _ in dilations])
        self.classes = nn.Conv3d(planes, classes, 3, padding=1)

    def forward(self, x):
        x = F.relu(self.conv0(x.unsqueeze(1)))
        y = sum(self.bn2[i](self.conv2[i](F.relu(self.bn1[i](self.conv1[i](x))))) for i in range(len(self.conv1)))
        return self.classes(F.relu(y + x))


class Lmscnet(nn.Module):
    def __init__(self, f, classes=20):
        super().__init__()
        f15, f2, f25, h2, h4, h8 = f * 3 // 2, 2 * f, f * 5 // 2, f // 2, f // 4, f // 8
        c = lambda i, o: nn.Conv2d(i, o, 3, padding=1)
        up = lambda i, o, k, s, p: nn.ConvTranspose2d(i, o, k, stride=s, padding=p)
        self.enc = nn.ModuleList([c(f, f), c(f, f), c(f, f15), c(f15, f15), c(f15, f2), c(f2, f2), c(f2, f25), c(f25, f25)])
        self.o18, self.u18_12, self.u18_11, self.u18 = c(f25, h8), up(h8, h8, 4, 4, 0), up(h8, h8, 8, 8, 0), up(h8, h8, 6, 2, 2)
        self.c14, self.o14, self.u14_11, self.u14 = c(f2 + h8, f2), c(f2, h4), up(h4, h4, 4, 4, 0), up(h4, h4, 6, 2, 2)
        self.c12, self.o12, self.u12 = c(f15 + h4 + h8, f15), c(f15, h2), up(h2, h2, 6, 2, 2)
        self.c11 = c(f + h2 + h4 + h8, f)
        self.head = SegHead(8, classes, [1, 2, 3])

    def forward(self, x):
        e = self.enc
        s11 = F.relu(e[1](F.relu(e[0](x))))
        s12 = F.relu(e[3](F.relu(e[2](F.max_pool2d(s11, 2)))))
        s14 = F.relu(e[5](F.relu(e[4](F.max_pool2d(s12, 2)))))
        s18 = F.relu(e[7](F.relu(e[6](F.max_pool2d(s14, 2)))))
        o18 = self.o18(s18)
        out = F.relu(self.c14(torch.cat([self.u18(o18), s14], 1)))
        o14 = self.o14(out)
        out = F.relu(self.c12(torch.cat([self.u14(o14), s12, self.u18_12(o18)], 1)))
        o12 = self.o12(out)
        o11 = F.relu(self.c11(torch.cat([self.u12(o12), s11, self.u14_11(o14), self.u18_11(o18)], 1)))
        return self.head(o11).permute(0, 1, 3, 4, 2)


def main():
    x, y, z, batch, steps, threads = map(int, sys.argv[1:7])
    torch.set_num_threads(threads)
    torch.manual_seed(0)
    model = Lmscnet(z)
    opt = torch.optim.AdamW(model.parameters(), lr=4e-4)
    inp = (torch.rand(batch, z, x, y) > 0.9).float()
    target = torch.randint(0, 20, (batch, x, y, z))
    weight = torch.linspace(0.5, 1.5, 20)
    times = []
    for s in range(steps + 1):
        t0 = time.perf_counter()
        loss = F.cross_entropy(model(inp), target, weight=weight, ignore_index=255)
        opt.zero_grad()
        loss.backward()
        opt.step()
        if s > 0:
            times.append(time.perf_counter() - t0)
    times.sort()
    print("%.6f" % times[len(times) // 2])


if __name__ == "__main__":
    main()
