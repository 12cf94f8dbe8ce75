#!/usr/bin/env python3
"""Independent oracle for the evaluator tests: the semantics of semantic-kitti-api's
evaluate_completion.py (shared/spec/semantickitti.md section 5) written out with numpy, so the C++
scores.txt can be compared byte for byte.

usage: official_completion.py CLASS_YAML DATASET_ROOT PRED_ROOT SEQUENCE[,SEQUENCE...] OUT_DIR
"""
import os
import sys

import numpy as np
import yaml


def main():
    class_yaml, dataset, predictions, sequences, out_dir = sys.argv[1:6]
    with open(class_yaml) as f:
        cfg = yaml.safe_load(f)
    learning_map = cfg["learning_map"]
    inv = cfg["learning_map_inv"]
    names = cfg["labels"]
    n_classes = len(inv)
    lut = np.zeros(max(learning_map) + 100, dtype=np.int32)
    lut[list(learning_map.keys())] = list(learning_map.values())
    lut[lut == 0] = 255  # learning_map's 0 means "ignore" for completion
    lut[0] = 0           # except raw 0, which is "empty"
    conf = np.zeros((n_classes, n_classes), dtype=np.int64)
    for seq in sequences.split(","):
        gt_dir = os.path.join(dataset, "sequences", seq, "voxels")
        for name in sorted(f for f in os.listdir(gt_dir) if f.endswith(".label")):
            gt = np.fromfile(os.path.join(gt_dir, name), dtype=np.uint16)
            bits = np.fromfile(os.path.join(gt_dir, name[:-6] + ".invalid"), dtype=np.uint8)
            invalid = np.unpackbits(bits)[: gt.size]
            pred = np.fromfile(os.path.join(predictions, "sequences", seq, "predictions", name),
                               dtype=np.uint16)
            g = lut[gt]
            p = lut[pred]
            keep = (g != 255) & (invalid != 1)
            np.add.at(conf, (p[keep], g[keep]), 1)
    tp = np.diag(conf)
    fp = conf.sum(axis=1) - tp
    fn = conf.sum(axis=0) - tp
    iou = tp / (tp + fp + fn + 1e-15)
    eps = np.finfo(np.float32).eps
    scores = {
        "iou_completion": float(np.sum(conf[1:, 1:]) / (np.sum(conf) - conf[0, 0])),
        "iou_mean": float(iou[1:].mean()),
    }
    for c in range(1, n_classes):
        scores["iou_" + names[inv[c]]] = float(iou[c])
    with open(os.path.join(out_dir, "scores.txt"), "w") as f:
        yaml.dump(scores, f, default_flow_style=False)
    precision = np.sum(conf[1:, 1:]) / (np.sum(conf[1:, :]) + eps)
    recall = np.sum(conf[1:, 1:]) / (np.sum(conf[:, 1:]) + eps)
    with open(os.path.join(out_dir, "extra.txt"), "w") as f:
        f.write("%s %s\n" % (float(precision).hex(), float(recall).hex()))
        f.write(" ".join(str(int(v)) for v in conf.reshape(-1)) + "\n")


if __name__ == "__main__":
    main()
