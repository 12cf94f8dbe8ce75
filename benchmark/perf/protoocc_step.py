#!/usr/bin/env python3
"""The baseline of bench_protoocc_step: the same ProtoOcc training step (forward, the whole L_base,
backward, AdamW) in PyTorch (Debian's python3-torch), on the network of
tests/trainer/protoocc_network.py, float32, with the C++ bench's inputs (random images, sequence
00's P2 and Tr, random labels and depth targets). Prints its parameter count, the SHA-256 of its
sorted "name shape" lines (the C++ bench compares both with its own model), the median step and
the peak RSS.
usage: protoocc_step.py CONFIG_JSON BATCH STEPS THREADS LR"""
import hashlib
import json
import os
import resource
import sys
import time

import torch

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tests",
                                "trainer"))
import protoocc_network as pn  # noqa: E402


def inputs(cfg, b):
    w, h = cfg["width"], cfg["height"]
    p2 = torch.tensor(pn.KITTI_P2, dtype=torch.float64).view(3, 4)
    p2[:2] *= w / 1241.0
    tr = torch.eye(4, dtype=torch.float64)
    tr[:3] = torch.tensor(pn.KITTI_TR, dtype=torch.float64).view(3, 4)
    f64 = dict(dtype=torch.float64)
    geometry = (p2.repeat(b, 1, 1), tr.repeat(b, 1, 1), torch.eye(3, **f64).repeat(b, 1, 1),
                torch.zeros(b, 3, **f64), torch.eye(4, **f64).repeat(b, 1, 1))
    x, y, z = cfg["grid_dims"]
    output = torch.randint(0, 20, (b, x, y, z))
    output[output > 12] = 0  # mostly empty, as scenes are
    target = output.view(b, x // 2, 2, y // 2, 2, z // 2, 2).amax((2, 4, 6))
    depth = torch.randint(-1, cfg["bins"], (b, h // 16, w // 16))
    return torch.randn(b, 3, h, w), geometry, target, output, depth


def main():
    cfg = json.loads(sys.argv[1])
    batch, steps, threads = (int(a) for a in sys.argv[2:5])
    lr = float(sys.argv[5])
    torch.set_num_threads(threads)
    torch.manual_seed(1)
    model = pn.ProtoOccNet(cfg)
    model.train()
    opt = torch.optim.AdamW(model.parameters(), lr=lr)
    image, geometry, target, output, depth = inputs(cfg, batch)
    tables = pn.query_tables()
    loss_value = [0.0]

    def step():
        opt.zero_grad()
        loss = pn.base_loss(model(image, *geometry), target, output, depth, cfg, tables)
        loss.backward()
        opt.step()
        loss_value[0] = float(loss)

    step()  # the first step allocates; not timed
    times = []
    for _ in range(steps):
        t0 = time.perf_counter()
        step()
        times.append(time.perf_counter() - t0)
    times.sort()
    names = "\n".join(pn.parameter_names(model)) + "\n"
    print("parameters %d" % sum(p.numel() for p in model.parameters()))
    print("names %s" % hashlib.sha256(names.encode()).hexdigest())
    print("step %.6f" % times[len(times) // 2])
    print("loss %.6f" % loss_value[0])
    print("rss %.6f" % (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / (1024.0 * 1024.0)))


if __name__ == "__main__":
    main()
