#!/usr/bin/env python3
"""Transcriptions of the two label-downscaling rules of the originals (test oracle, numpy).

LMSCNet's labels_downscale.py `majority_pooling`: per block, np.unique with counts; if any value
other than 0 and 255 is present, keep only those; else, if 0 is present, drop 255; the value with
the largest count (np.argmax: first, i.e. lowest, on a tie). MonoScene's `_downsample_label`: if
the block's 0 + 255 voxels are more than 95 % of it, 0 when strictly more 0 than 255, else 255;
otherwise np.argmax(np.bincount) of the other values.

argv: INPUT (uint8 grid, x-major then y then z, as the C++ grid's linear index) NX NY NZ FACTOR
OUT_LMSCNET OUT_MONOSCENE.
"""
import sys

import numpy as np


def majority_pooling(grid, k):
    out = np.zeros((grid.shape[0] // k, grid.shape[1] // k, grid.shape[2] // k), dtype=np.uint8)
    for x in range(out.shape[0]):
        for y in range(out.shape[1]):
            for z in range(out.shape[2]):
                block = grid[x * k:(x + 1) * k, y * k:(y + 1) * k, z * k:(z + 1) * k]
                unique, counts = np.unique(block, return_counts=True)
                classes = (unique != 0) & (unique != 255)
                if classes.any():
                    unique, counts = unique[classes], counts[classes]
                elif (unique == 0).any():
                    unique, counts = unique[unique != 255], counts[unique != 255]
                out[x, y, z] = unique[np.argmax(counts)]
    return out


def monoscene(grid, k):
    out = np.zeros((grid.shape[0] // k, grid.shape[1] // k, grid.shape[2] // k), dtype=np.uint8)
    for x in range(out.shape[0]):
        for y in range(out.shape[1]):
            for z in range(out.shape[2]):
                block = grid[x * k:(x + 1) * k, y * k:(y + 1) * k, z * k:(z + 1) * k].flatten()
                empty = np.sum((block == 0) | (block == 255))
                if empty > 0.95 * k * k * k:
                    zeros = np.sum(block == 0)
                    ignored = np.sum(block == 255)
                    out[x, y, z] = 0 if zeros > ignored else 255
                else:
                    rest = block[(block > 0) & (block < 255)]
                    out[x, y, z] = np.argmax(np.bincount(rest))
    return out


def main():
    path, nx, ny, nz, k, out_l, out_m = sys.argv[1:8]
    grid = np.fromfile(path, dtype=np.uint8).reshape(int(nx), int(ny), int(nz))
    majority_pooling(grid, int(k)).tofile(out_l)
    monoscene(grid, int(k)).tofile(out_m)


main()
