# The synthetic default on 2 CPU cores: LMSCNet-SS on the pack grid coarsened 4x (64 x 64 x 8),
# 40 epochs at lr 1e-3 (x0.1 from epoch 32), batch 2, EMA 0.97 (trainer/configs/cpu-methods.yaml,
# whose comment explains the proportions), trained on sequence 00, validated on the refined labels
# of 08. Sized so that one seed of Tables I-III (41 runs) takes under half an hour on the demo's
# synthetic pack (10 frames per sequence); with the three seeds below they are 123 runs (the
# measured wall time is in docs/benchmark.md). The paper's 20 epochs are 40 here: epoch-valued
# keys (DPR-Occ's E_w) are doubled. Not the paper's data, backbone or grid: every report says so.
name: cpu-small
description: synthetic default, LMSCNet-SS at 64 x 64 x 8, 40 epochs, 2 CPU cores
trainer_config: cpu-methods.yaml
overrides:
  train: {validate_every: 0}     # the runner scores the final model itself
epoch_scale: 2.0
device: cpu
method_defaults:
  dpr-occ: {warmup_epochs: 12}   # paper units: 24 of 40 epochs
seeds: [1, 2, 3]                 # every row three times; the report gives means and t-intervals
scheduler: {cpus: 2, memory: 4G, time: "01:00:00"}   # per run (occnl-bench plan); about 3 min each here
data_note: a coarse grid (the pack grid / 4) and few frames; on the synthetic default, not SemanticKITTI
