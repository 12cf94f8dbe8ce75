# The synthetic default on 2 CPU cores: LMSCNet-SS on the pack grid coarsened 4x (64 x 64 x 8),
# batch 2, lr 1e-3, trained on sequence 00, validated on the refined labels of 08
# (trainer/configs/cpu-methods.yaml). The paper's schedule at twice its epochs (epoch_scale 2,
# issue #28): every epoch-valued key is scaled, and `occnl-bench list` prints them: 20 -> 40
# epochs, the lr step 18 -> 35 (the last 3 epochs -> the last 6), E_w 12 -> 24, gamma 2 -> 1 a
# epoch, the teacher's horizon 4.17 -> 8.33 epochs (d = 0.999 over the paper's 240 steps an epoch)
# and the prototype bank's 0.42 -> 0.83 (0.01 a step). Sized so that one seed of Tables I-III
# (41 runs) takes under half an hour on the demo's synthetic pack (10 frames per sequence); with
# the three seeds below they are 123 runs (the measured wall time is in docs/benchmark.md). Not the
# paper's data, backbone or grid: every report says so.
name: cpu-small
description: synthetic default, LMSCNet-SS at 64 x 64 x 8, 40 epochs, 2 CPU cores
trainer_config: cpu-methods.yaml
overrides:
  train: {validate_every: 0}     # the runner scores the final model itself
schedule: {epochs: 20, lr_steps: [18], ema_horizon_epochs: 4.1667}   # paper units
epoch_scale: 2.0
device: cpu
method_defaults:
  dpr-occ: {warmup_epochs: 12, gamma: 2, proto_horizon_epochs: 0.41667}   # paper units
seeds: [1, 2, 3]                 # every row three times; the report gives means and t-intervals
scheduler: {cpus: 2, memory: 4G, time: "01:00:00"}   # per run (occnl-bench plan); about 3 min each here
data_note: a coarse grid (the pack grid / 4) and few frames; on the synthetic default, not SemanticKITTI
