"""OccNL packs as a PyTorch dataset: the (input occupancy, target) pairs occnl-train trains on.

    from occnl_pack.torch import PackDataset
    ds = PackDataset("/data/occnl-v1", "asym-50", "train", "/data/semantic-kitti")
    x, y = ds[0]      # x float32 [Z, X, Y] (0/1), y int64 [X, Y, Z] (0 empty, 1..19, 255 ignored)
    loader = torch.utils.data.DataLoader(ds, batch_size=2, shuffle=True, num_workers=2)

The target is the variant's labels exactly as the pack stores them (the pack's own noise, not
drawn again); the input is the frame's occupancy from INPUT_ROOT/sequences/SS/voxels/FFFFFF.bin,
the SemanticKITTI input the trainer reads. Frames come in the trainer's order: the split's
sequences as the recipe lists them, each sequence's frames as the manifest lists them.

downsample=k coarsens both as the trainer's `downsample` does: the input by "any voxel of the
block occupied", the target by `rule` (lmscnet: LMSCNet's majority pooling; monoscene:
MonoScene's _downsample_label; protoocc: ProtoOcc's downsample_voxel; docs/pack-format.md).
layout="xyz" gives the input as [X, Y, Z] instead of the trainer's [Z, X, Y] (height as channels).
ds.load(i, flip_x, flip_y) is the trainer's flip augmentation of item i (target along x / y, input
along the same axes); the trainer draws the flips per (seed, epoch, position).
"""
import os

import numpy as np
import torch

from occnl_pack import Pack

RULES = ("lmscnet", "monoscene", "protoocc")


def _blocks(grid, k):
    """grid [X, Y, Z] -> [X/k, Y/k, Z/k, k^3], each coarse voxel's block in a row."""
    nx, ny, nz = grid.shape
    if nx % k or ny % k or nz % k:
        raise ValueError("downsample %d does not divide the grid %s" % (k, grid.shape))
    b = grid.reshape(nx // k, k, ny // k, k, nz // k, k).transpose(0, 2, 4, 1, 3, 5)
    return b.reshape(nx // k, ny // k, nz // k, k * k * k)


def downsample_labels(labels, k, rule="lmscnet"):
    """Train-id labels [X, Y, Z] (255 ignored) coarsened by k with one of RULES."""
    if rule not in RULES:
        raise ValueError("rule %r: expected one of %s" % (rule, ", ".join(RULES)))
    if k == 1:
        return labels.copy()
    b = _blocks(labels, k)
    counts = np.stack([(b == c).sum(axis=-1) for c in range(20)], axis=-1)  # [.., 20]
    ignored = (b == 255).sum(axis=-1)
    classes = counts[..., 1:]
    has_class = classes.max(axis=-1) > 0
    majority = (np.argmax(classes, axis=-1) + 1).astype(np.uint8)  # lowest id on a tie
    if rule == "lmscnet":
        rest = np.where(counts[..., 0] > 0, 0, 255).astype(np.uint8)
        return np.where(has_class, majority, rest).astype(np.uint8)
    if rule == "monoscene":
        free = counts[..., 0] + ignored
        rest = np.where(counts[..., 0] > ignored, 0, 255).astype(np.uint8)
        return np.where(free > 0.95 * b.shape[-1], rest, majority).astype(np.uint8)
    largest = (19 - np.argmax(classes[..., ::-1] > 0, axis=-1)).astype(np.uint8)
    rest = np.where(ignored > counts[..., 0], 255, 0).astype(np.uint8)
    return np.where(has_class, largest, rest).astype(np.uint8)


def downsample_occupancy(occupied, k):
    """0/1 occupancy [X, Y, Z] coarsened by k: a block is occupied if any voxel of it is."""
    if k == 1:
        return occupied.copy()
    return _blocks(occupied, k).max(axis=-1).astype(np.uint8)


def read_voxel_bits(path, dims):
    """A SemanticKITTI bit-packed voxel file (.bin, .invalid): 1 bit per voxel, MSB first."""
    data = np.fromfile(path, dtype=np.uint8)
    n = int(np.prod(dims))
    if data.size != (n + 7) // 8:
        raise ValueError("%s: %d bytes, expected %d (1 bit per voxel of %s)"
                         % (path, data.size, (n + 7) // 8, "x".join(map(str, dims))))
    return np.unpackbits(data)[:n].reshape(dims)


class PackDataset(torch.utils.data.Dataset):
    def __init__(self, pack, variant, split, input_root, downsample=1, rule="lmscnet",
                 layout="zxy", max_frames=0):
        self.pack = pack if isinstance(pack, Pack) else Pack(pack)
        if variant not in self.pack.variants():
            raise KeyError("%s: no variant %s (it has %s)"
                           % (self.pack.path, variant, ", ".join(self.pack.variants())))
        splits = self.pack.manifest["recipe"]["splits"]
        if split not in splits:
            raise KeyError("%s: no split %s (the recipe has %s)" % (self.pack.path, split, ", ".join(splits)))
        if rule not in RULES:
            raise ValueError("rule %r: expected one of %s" % (rule, ", ".join(RULES)))
        if layout not in ("zxy", "xyz"):
            raise ValueError("layout %r: expected zxy or xyz" % layout)
        self.variant, self.split, self.input_root = variant, split, input_root
        self.downsample, self.rule, self.layout = int(downsample), rule, layout
        by_sequence = {}
        for s, f in self.pack.frames(variant):
            by_sequence.setdefault(s, []).append(f)
        self.frames = []
        for s in splits[split]:
            if not by_sequence.get(s):
                raise KeyError("%s: variant %s has no frames of sequence %s" % (self.pack.path, variant, s))
            self.frames += [(s, f) for f in by_sequence[s]]
        if max_frames > 0:
            self.frames = self.frames[:max_frames]

    def __len__(self):
        return len(self.frames)

    def input_path(self, i):
        s, f = self.frames[i]
        return os.path.join(self.input_root, "sequences", s, "voxels", "%06d.bin" % f)

    def load(self, i, flip_x=False, flip_y=False):
        s, f = self.frames[i]
        path = self.input_path(i)
        if not os.path.isfile(path):
            raise FileNotFoundError("%s: no input voxels for frame %d of sequence %s (the trainer then "
                                    "voxelizes the scan itself; make them with occnl voxelize)" % (path, f, s))
        labels, _ = self.pack.frame(self.variant, s, f)
        target = downsample_labels(labels, self.downsample, self.rule)
        occ = downsample_occupancy(read_voxel_bits(path, self.pack.dims), self.downsample)
        y = torch.from_numpy(target.astype(np.int64))
        x = torch.from_numpy(occ.astype(np.float32))
        if flip_x:
            y, x = y.flip(0), x.flip(0)
        if flip_y:
            y, x = y.flip(1), x.flip(1)
        if self.layout == "zxy":
            x = x.permute(2, 0, 1)
        return x.contiguous(), y.contiguous()

    def __getitem__(self, i):
        return self.load(i)
