# The OccNL v1 label packs (paper III; shared/spec/protocol.md). Read by `occnl pack build`.
# Everything here decides the bytes of the pack, and is recorded in its manifest.
name: occnl
version: 1
seed: 20250101          # the counter-based noise RNG's seed
grid:                   # SemanticKITTI's SSC grid in the velodyne frame of each frame's scan
  origin: [0.0, -25.6, -2.0]
  voxel_size: 0.2
  dims: [256, 256, 32]
splits:
  train: [0, 1, 2, 3, 4, 5, 6, 7, 9, 10]
  valid: [8]
refine:                 # ground-truth refinement (paper III-B, SCPNet-style)
  mode: moving          # dynamic = raw moving ids 252-259, one box per instance of the current scan
  fill: 0               # removed voxels become empty
  margin: 0
  mask_scans: 0
compression:
  zstd_level: 3
variants:
  - {name: refined, kind: refined, splits: [train, valid]}       # clean labels; evaluation uses valid
  - {name: asym-0, kind: asymmetric, rate: 0.0, splits: [train]}
  - {name: asym-20, kind: asymmetric, rate: 0.2, splits: [train]}
  - {name: asym-50, kind: asymmetric, rate: 0.5, splits: [train]}   # light
  - {name: asym-70, kind: asymmetric, rate: 0.7, splits: [train]}   # moderate
  - {name: asym-90, kind: asymmetric, rate: 0.9, splits: [train]}   # heavy
  - {name: trail-mild, kind: trailing, preset: mild, splits: [train]}
  - {name: trail-moderate, kind: trailing, preset: moderate, splits: [train]}
  - {name: trail-severe, kind: trailing, preset: severe, splits: [train]}
