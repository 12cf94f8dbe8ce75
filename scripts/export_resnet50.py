#!/usr/bin/env python3
"""Writes a torchvision ResNet's weights as the plain dict that occnl-train's
`model.image_weights: FILE` reads (ProtoOcc's image backbone; docs/training.md).

Where you have internet:   scripts/export_resnet50.py --out resnet50-imagenet.pt
    torchvision's resnet50(weights="IMAGENET1K_V1"), which is mmdet's torchvision://resnet50.
Offline (tests):           scripts/export_resnet50.py --random --seed 1 --out r.pt
    the same layout with torchvision's random initialisation.

The classifier (fc.*) is dropped; the file is dict(name -> tensor) saved with torch.save (LibTorch
1.13 reads a plain dict, not an OrderedDict)."""
import argparse
import hashlib
import os
import sys


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True, help="the file to write")
    ap.add_argument("--depth", default="resnet50",
                    choices=["resnet18", "resnet34", "resnet50", "resnet101"])
    ap.add_argument("--random", action="store_true", help="random weights (no download)")
    ap.add_argument("--seed", type=int, default=0, help="the seed of --random")
    args = ap.parse_args()
    if os.path.lexists(args.out):
        sys.exit(f"export_resnet50.py: {args.out}: exists; choose a new file name (nothing written)")
    try:
        import torch
        import torchvision
    except ImportError as e:
        sys.exit(f"export_resnet50.py: {e} (apt-get install python3-torchvision)")
    torch.manual_seed(args.seed)
    build = getattr(torchvision.models, args.depth)
    model = build(weights=None if args.random else "IMAGENET1K_V1")
    state = {k: v.detach().clone() for k, v in model.state_dict().items() if not k.startswith("fc.")}
    tmp = f"{args.out}.occnl-tmp.{os.uname().nodename}.{os.getpid()}"
    try:
        torch.save(state, tmp)
        os.rename(tmp, args.out)  # whole or not at all
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)
    with open(args.out, "rb") as f:
        digest = hashlib.sha256(f.read()).hexdigest()
    print(f"{args.out}: {args.depth} ({'random' if args.random else 'IMAGENET1K_V1'}), "
          f"{len(state)} tensors, sha256 {digest}")


if __name__ == "__main__":
    main()
