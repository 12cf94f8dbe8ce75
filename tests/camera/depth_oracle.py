#!/usr/bin/env python3
"""An independent numpy restatement of BEVDet's points2depthmap + get_downsampled_gt_depth, the
LiDAR depth targets ProtoOcc trains its depth net with. OFFSET is where the bins' edges sit, in
steps below d_min: 1 in BEVDet, 0.5 in ProtoOcc's SemanticKITTI view transformer (which overrides
get_downsampled_gt_depth with dbound[2] / 2).
Usage: depth_oracle.py POINTS.bin MATRICES.txt OUT.txt
MATRICES.txt: line 1 the 12 numbers of P2 (3x4), line 2 the 16 of Tr (4x4), line 3 the 9 of
post_rot (3x3), line 4 the 3 of post_tran, line 5: W H patch d_min d_max step OFFSET.
Writes one integer per patch, row-major: the depth bin, or -1 for no point."""
import sys

import numpy as np


def main():
    pts = np.fromfile(sys.argv[1], dtype=np.float32).reshape(-1, 4)[:, :3].astype(np.float64)
    rows = [list(map(float, l.split())) for l in open(sys.argv[2]) if l.strip()]
    p2 = np.array(rows[0]).reshape(3, 4)
    tr = np.array(rows[1]).reshape(4, 4)
    post_rot = np.array(rows[2]).reshape(3, 3)
    post_tran = np.array(rows[3])
    w, h, patch = int(rows[4][0]), int(rows[4][1]), int(rows[4][2])
    d_min, d_max, step, offset = rows[4][3], rows[4][4], rows[4][5], rows[4][6]
    homo = np.concatenate([pts, np.ones((len(pts), 1))], axis=1)
    img = (p2 @ tr @ homo.T).T  # (u d, v d, d)
    depth = img[:, 2]
    front = depth > 1e-6
    uv = np.zeros((len(pts), 3))
    uv[front, :2] = img[front, :2] / depth[front, None]
    uv[:, 2] = 1.0
    uv = uv @ post_rot.T + post_tran  # the augmented image's pixel coordinates
    x = np.round(uv[:, 0])  # half to even, as torch.round
    y = np.round(uv[:, 1])
    keep = front & (x >= 0) & (x < w) & (y >= 0) & (y < h) & (depth >= d_min) & (depth < d_max)
    dmap = np.zeros((h, w))
    order = np.argsort(-depth[keep])  # nearest last, so it wins the assignment
    xi, yi, dk = x[keep].astype(int)[order], y[keep].astype(int)[order], depth[keep][order]
    dmap[yi, xi] = dk
    blocks = dmap.reshape(h // patch, patch, w // patch, patch).transpose(0, 2, 1, 3)
    blocks = np.where(blocks == 0.0, 1e5, blocks).reshape(h // patch, w // patch, -1).min(axis=2)
    bins = int(round((d_max - d_min) / step))
    v = (blocks - (d_min - offset * step)) / step
    v = np.where((v < bins + 1) & (v >= 0.0), v, 0.0)
    target = v.astype(np.int64) - 1  # one_hot(D + 1)[:, 1:]: class 0 means no target
    with open(sys.argv[3], "w") as f:
        f.write("\n".join(str(int(t)) for t in target.ravel()) + "\n")


if __name__ == "__main__":
    main()
