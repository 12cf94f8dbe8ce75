#!/usr/bin/env python3
"""Writes what occnl_pack.torch.PackDataset yields, for PythonDatasetTest.cpp to compare with the
trainer's FrameSource: its frames as "SS FFFFFF" lines, then per item the input's float32 bytes
followed by the target's int64 bytes (item 0 again flipped along x and y at the end).

argv: SCRIPTS_DIR PACK VARIANT SPLIT INPUT_ROOT DOWNSAMPLE RULE OUT_FRAMES OUT_BYTES
"""
import sys

sys.path.insert(0, sys.argv[1])
from occnl_pack.torch import PackDataset  # noqa: E402

_, _, pack, variant, split, root, k, rule, out_frames, out_bytes = sys.argv
ds = PackDataset(pack, variant, split, root, downsample=int(k), rule=rule)
with open(out_frames, "w") as f:
    for s, frame in ds.frames:
        f.write("%s %06d\n" % (s, frame))
with open(out_bytes, "wb") as f:
    for x, y in [ds[i] for i in range(len(ds))] + [ds.load(0, True, True)]:
        f.write(x.numpy().tobytes())
        f.write(y.numpy().tobytes())
