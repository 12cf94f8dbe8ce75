"""ProtoOcc's x2 label rule (its voxel head's `downsample_voxel` on SemanticKITTI), restated with
the tensor operations it names in shared/spec/protoocc.md: per 2x2x2 block, torch.mode of the 8
values; for a block with any value other than 0 and 255, the largest such value (255 taken as -1
before the sort). python3-torch, CPU (where torch.mode gives the smaller value on a tie).

argv: INPUT (uint8 grid, x-major, then y, then z) NX NY NZ OUTPUT."""
import sys

import numpy as np
import torch


def main(path, nx, ny, nz, out_path):
    nx, ny, nz = int(nx), int(ny), int(nz)
    grid = torch.from_numpy(np.fromfile(path, dtype=np.uint8).astype(np.int64)).view(1, nx, ny, nz)
    blocks = grid.view(1, nx // 2, 2, ny // 2, 2, nz // 2, 2).permute(0, 1, 3, 5, 2, 4, 6).flatten(4)
    out, _ = torch.mode(blocks, dim=-1)
    has_class = ~((blocks == 0) | (blocks == 255)).all(dim=-1)
    chosen = blocks[has_class].clone()
    chosen[chosen == 255] = -1
    out[has_class] = chosen.sort(dim=-1)[0][:, -1]
    out.numpy().astype(np.uint8).tofile(out_path)


if __name__ == "__main__":
    main(*sys.argv[1:6])
