#!/usr/bin/env python3
"""Read OccNL label packs from Python (numpy + Debian's python3-zstandard).

    import occnl_pack
    pack = occnl_pack.Pack("/data/occnl-v1")
    labels, invalid = pack.frame("asym-50", "00", 0)   # uint8 (256, 256, 32) each
    pack.verify_frame("asym-50", "00", 0)              # raises ValueError on any mismatch
    T = pack.transitions("asym-50", "train")           # int64 (20, 20): refined -> asym-50

Labels are train ids (0 empty, 1..19 classes, 255 ignored); invalid is 0/1; both are indexed
[x][y][z] like SemanticKITTI's voxel files. The format is docs/pack-format.md.

transitions(variant, split) is the realised clean -> noisy count matrix the manifest records:
T[c, n] voxels with refined train id c and noisy train id n, over the voxels evaluated on both
sides; with ignored=True it returns (T, clean_only, noisy_only), the per-class voxels ignored on
the other side. Row sums plus clean_only are the refined frames' class counts.

occnl_pack.torch.PackDataset(pack, variant, split, input_root) is a torch Dataset of (input
occupancy, target) pairs, the batches occnl-train trains on (needs python3-torch).

Installed by the OccNL package on python3's path (lib/python3/dist-packages); from a source tree,
put scripts/ on PYTHONPATH. Command line:
    python3 -m occnl_pack PACK [--variant refined] [--sequence 08] [--frame 0] [--npy OUT.npy] [--verify]
    python3 -m occnl_pack PACK --variant asym-50 --transitions train [--npy T.npy]
    (from a source tree: python3 scripts/occnl_pack ...)
"""
import argparse
import hashlib
import json
import os
import struct
import sys

import numpy as np
import zstandard

MAGIC = b"OCCNLPK1"
FORMAT_VERSION = 1
HEADER = 32


def decode(data, dims, what="frame"):
    """Decodes the bytes of a frame file into (labels, invalid) arrays of shape dims."""
    if len(data) < HEADER:
        raise ValueError("%s: truncated (%d bytes)" % (what, len(data)))
    magic, version, nx, ny, nz, size = struct.unpack("<8sIIIIQ", data[:HEADER])
    if magic != MAGIC:
        raise ValueError("%s: not an OccNL pack frame" % what)
    if version != FORMAT_VERSION:
        raise ValueError("%s: format version %d, this reader knows %d" % (what, version, FORMAT_VERSION))
    if (nx, ny, nz) != tuple(dims):
        raise ValueError("%s: grid %s, expected %s" % (what, (nx, ny, nz), tuple(dims)))
    n = nx * ny * nz
    content = zstandard.ZstdDecompressor().decompress(data[HEADER:], max_output_size=size)
    if len(content) != size or size != n + (n + 7) // 8:
        raise ValueError("%s: content of %d bytes, expected %d" % (what, len(content), n + (n + 7) // 8))
    buf = np.frombuffer(content, dtype=np.uint8)
    labels = buf[:n].reshape(dims)
    invalid = np.unpackbits(buf[n:])[:n].reshape(dims)
    return labels, invalid, content


class Pack:
    def __init__(self, path):
        self.path = path
        with open(os.path.join(path, "manifest.json")) as f:
            self.manifest = json.load(f)
        if self.manifest.get("format") != "occnl-pack":
            raise ValueError("%s: not an OccNL pack" % path)
        self.dims = tuple(self.manifest["recipe"]["grid"]["dims"])
        self.pack_id = self.manifest["pack_id"]

    def variants(self):
        return [v["name"] for v in self.manifest["variants"]]

    def entry(self, variant, sequence, frame):
        for v in self.manifest["variants"]:
            if v["name"] == variant:
                for e in v["frames"].get("%02d" % int(sequence), []):
                    if e["frame"] == int(frame):
                        return e
        raise KeyError("%s: no frame %s of sequence %s in variant %s" % (self.path, frame, sequence, variant))

    def frames(self, variant):
        for v in self.manifest["variants"]:
            if v["name"] == variant:
                return [(s, e["frame"]) for s, es in sorted(v["frames"].items()) for e in es]
        raise KeyError(variant)

    def transitions(self, variant, split="train", ignored=False):
        for v in self.manifest["variants"]:
            if v["name"] != variant:
                continue
            t = v.get("transitions")
            if t is None:
                raise KeyError("%s: variant %s records no transitions (the clean side, or a pack built "
                               "before they were recorded: occnl pack stats --transitions counts them)"
                               % (self.path, variant))
            if split not in t:
                raise KeyError("%s: variant %s has no %s split (it has %s)"
                               % (self.path, variant, split, ", ".join(sorted(t))))
            s = t[split]
            m = np.array(s["matrix"], dtype=np.int64)
            if m.shape != (20, 20):
                raise ValueError("%s: %s %s transition matrix has shape %s" % (self.path, variant, split, m.shape))
            if ignored:
                return m, np.array(s["clean_only"], dtype=np.int64), np.array(s["noisy_only"], dtype=np.int64)
            return m
        raise KeyError("%s: no variant %s" % (self.path, variant))

    def frame(self, variant, sequence, frame):
        e = self.entry(variant, sequence, frame)
        with open(os.path.join(self.path, e["file"]), "rb") as f:
            labels, invalid, _ = decode(f.read(), self.dims, e["file"])
        return labels, invalid

    def verify_frame(self, variant, sequence, frame):
        e = self.entry(variant, sequence, frame)
        with open(os.path.join(self.path, e["file"]), "rb") as f:
            data = f.read()
        if len(data) != e["bytes"]:
            raise ValueError("%s: %d bytes, manifest says %d" % (e["file"], len(data), e["bytes"]))
        if hashlib.sha256(data).hexdigest() != e["sha256"]:
            raise ValueError("%s: SHA-256 differs from the manifest" % e["file"])
        labels, _, content = decode(data, self.dims, e["file"])
        if hashlib.sha256(content).hexdigest() != e["content_sha256"]:
            raise ValueError("%s: content hash differs from the manifest" % e["file"])
        counts = np.bincount(np.where(labels == 255, 20, labels).ravel(), minlength=21)
        if counts.tolist() != e["counts"]:
            raise ValueError("%s: class counts differ from the manifest" % e["file"])
        return True


def main():
    ap = argparse.ArgumentParser(description="Read a frame of an OccNL pack")
    ap.add_argument("pack")
    ap.add_argument("--variant", default="refined")
    ap.add_argument("--sequence", default="08")
    ap.add_argument("--frame", type=int, default=0)
    ap.add_argument("--npy", help="save the labels as .npy (invalid as <name>.invalid.npy)")
    ap.add_argument("--raw", help="write labels then invalid bytes, flat, to this file")
    ap.add_argument("--verify", action="store_true", help="check hashes and counts against the manifest")
    ap.add_argument("--transitions", metavar="SPLIT",
                    help="print the variant's clean -> noisy matrix of this split (with --npy: save it)")
    args = ap.parse_args()
    pack = Pack(args.pack)
    if args.transitions:
        m = pack.transitions(args.variant, args.transitions)
        if args.npy:
            np.save(args.npy, m)
        np.savetxt(sys.stdout, m, fmt="%d")
        return 0
    labels, invalid = pack.frame(args.variant, args.sequence, args.frame)
    if args.verify:
        pack.verify_frame(args.variant, args.sequence, args.frame)
    if args.npy:
        np.save(args.npy, labels)
        np.save(os.path.splitext(args.npy)[0] + ".invalid.npy", invalid)
    if args.raw:
        with open(args.raw, "wb") as f:
            f.write(labels.tobytes())
            f.write(invalid.astype(np.uint8).tobytes())
    occupied = int(((labels > 0) & (labels < 20)).sum())
    print("%s %s %s/%06d: %s voxels, %d occupied, %d ignored, %d invalid%s" % (
        pack.pack_id, args.variant, "%02d" % int(args.sequence), args.frame, "x".join(map(str, labels.shape)),
        occupied, int((labels == 255).sum()), int(invalid.sum()), ", verified" if args.verify else ""))
