#!/usr/bin/python3
"""An independent numpy transcription of SCPNet's released label rectification (Codes-for-SCPNet
c0f55fa, "dataloader with label rectification/": pc_dataset.py SemKITTI_sk_multiscan and
dataset_semantickitti.py voxel_dataset / label_rectification), written from the steps of issue #16
and the released files, for comparing `occnl refine --mode scpnet` voxel by voxel.

  scpnet_oracle.py sequence SEQ_DIR VOXEL_LABEL FRAME CLASSES_YAML OUT [OFF]
  scpnet_oracle.py arrays XYZ_F32 LABELS_U32 TRAIN_U8 OUT [OFF]

OUT receives the rectified train ids (uint8, 256 x 256 x 32, C order). OFF is a comma list of
quirks to switch off: slab, exclusive-bounds, scpnet-grid, semantic-groups.
"""
import sys
import numpy as np
import yaml

SHAPE = (256, 256, 32)
MIN_VOLUME = [0, -25.6, -2]
MAX_VOLUME = [51.2, 25.6, 4.4]
DYNAMIC = [1, 4, 5, 6, 7, 8]


def read_matrix(values):
    m = np.zeros((4, 4))
    m[0, 0:4] = values[0:4]
    m[1, 0:4] = values[4:8]
    m[2, 0:4] = values[8:12]
    m[3, 3] = 1.0
    return m


def poses_of(seq_dir):
    tr = None
    for line in open(seq_dir + "/calib.txt"):
        key, content = line.strip().split(":")
        if key == "Tr":
            tr = read_matrix([float(v) for v in content.strip().split()])
    tr_inv = np.linalg.inv(tr)
    poses = []
    for line in open(seq_dir + "/poses.txt"):
        if not line.strip():
            continue
        p = read_matrix([float(v) for v in line.strip().split()])
        poses.append(np.matmul(tr_inv, np.matmul(p, tr)).astype(np.float32))
    return poses


def into_frame(points, pose0, pose):
    # Scan points (float32) into the current scan's frame, float32 throughout.
    h = np.hstack((points[:, :3], np.ones_like(points[:, :1])))
    world = np.sum(np.expand_dims(h, 2) * pose.T, axis=1)[:, :3]
    rel = world - pose0[:3, 3]
    return np.sum(np.expand_dims(rel, 2) * pose0[:3, :3], axis=1)


def fused_points(seq_dir, frame, following=4):
    poses = poses_of(seq_dir)
    n_labels = len(poses)  # one label file per scan in the sequences these tests write
    xyz = np.fromfile("%s/velodyne/%06d.bin" % (seq_dir, frame), dtype=np.float32).reshape((-1, 4))[:, :3]
    lab = np.fromfile("%s/labels/%06d.label" % (seq_dir, frame), dtype=np.uint32)
    parts, labels = [xyz], [lab]
    for k in range(1, following + 1):
        t = frame + k
        if t >= n_labels:
            continue
        pts = np.fromfile("%s/velodyne/%06d.bin" % (seq_dir, t), dtype=np.float32).reshape((-1, 4))
        parts.append(into_frame(pts, poses[frame], poses[t]))
        labels.append(np.fromfile("%s/labels/%06d.label" % (seq_dir, t), dtype=np.uint32))
    return np.concatenate(parts, 0).astype(np.float32), np.concatenate(labels, 0)


def completion_lut(classes_yaml):
    learning_map = yaml.safe_load(open(classes_yaml))["learning_map"]
    lut = np.zeros(max(learning_map.keys()) + 100, dtype=np.int32)
    lut[list(learning_map.keys())] = list(learning_map.values())
    lut[lut == 0] = 255
    lut[0] = 0
    return lut


def voxel_indices(xyz, off):
    """Each kept point's voxel index, and which points were kept."""
    if "scpnet-grid" in off:
        # The grid's own voxels: floor((p - origin) / 0.2) in float32, outside points dropped.
        origin = np.array([0, -25.6, -2], dtype=np.float32)
        ind = np.floor((xyz - origin) / np.float32(0.2))
        keep = np.all((ind >= 0) & (ind < np.array(SHAPE)), axis=1)
        return ind[keep].astype(np.int64), keep
    lo = np.asarray(MIN_VOLUME, dtype=np.float64)
    hi = np.asarray(MAX_VOLUME, dtype=np.float64)
    keep = np.ones(len(xyz), dtype=bool)
    for a in range(3):
        # A float64 scalar against a float32 array compares in float32 (NumPy 1.x value casting).
        keep &= ~(xyz[:, a] < np.float32(lo[a]))
        keep &= ~(xyz[:, a] > np.float32(hi[a]))
    pts = xyz[keep].copy()
    bias = (MAX_VOLUME[0] - MIN_VOLUME[0]) / 2
    lo[0] -= bias
    hi[0] -= bias
    pts[:, 0] = pts[:, 0] - np.float32(bias)
    step = (hi - lo) / (np.array(SHAPE) - 1)
    ind = np.floor((np.clip(pts, lo, hi) - lo) / step).astype(np.int64)
    return ind, keep


def rectify(train, xyz, labels, off):
    ind, keep = voxel_indices(xyz, off)
    groups = labels[keep] & 0xFFFF if "semantic-groups" not in off else labels[keep]
    vox = train.reshape(SHAPE).copy()
    seg = vox[ind[:, 0], ind[:, 1], ind[:, 2]]
    extra = 1 if "exclusive-bounds" in off else 0
    remove = None
    for c in DYNAMIC:
        of_c = (vox == c).astype(np.int64)
        g = groups[seg == c]
        if len(g) == 0:
            remove = of_c if "slab" not in off else of_c.astype(bool)
        elif of_c.sum() > 0:
            mask = np.zeros(SHAPE, dtype=np.int64)
            pos = ind[seg == c]
            for i in np.unique(g):
                p = pos[g == i]
                hi = p.max(axis=0)
                lo = p.min(axis=0)
                mask[lo[0]:hi[0] + extra, lo[1]:hi[1] + extra, lo[2]:hi[2] + extra] = 1
            remove = (of_c - mask) > 0
        # Neither case (points of c but no voxel of c left): the previous class's set again.
        if remove is not None:
            vox[remove] = 255  # an int array indexes the first axis: the slab quirk
    return vox


def main(argv):
    if argv[1] == "sequence":
        seq_dir, voxel_label, frame, classes, out = argv[2], argv[3], int(argv[4]), argv[5], argv[6]
        off = argv[7].split(",") if len(argv) > 7 else []
        xyz, labels = fused_points(seq_dir, frame)
        raw = np.fromfile(voxel_label, dtype=np.uint16)
        train = completion_lut(classes)[raw].astype(np.uint8)
    else:
        xyz = np.fromfile(argv[2], dtype=np.float32).reshape((-1, 3))
        labels = np.fromfile(argv[3], dtype=np.uint32)
        train = np.fromfile(argv[4], dtype=np.uint8)
        out = argv[5]
        off = argv[6].split(",") if len(argv) > 6 else []
    rectify(train, xyz, labels, off).astype(np.uint8).tofile(out)


if __name__ == "__main__":
    main(sys.argv)
