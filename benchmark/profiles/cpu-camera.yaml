# The camera model on the synthetic default on 2 CPU cores: ProtoOcc at the small preset
# (trainer/configs/protoocc-small.yaml: ResNet-18 with a 32-channel stem from random weights,
# 320 x 96 images, the pack grid coarsened 4x to 64 x 64 x 8, the splat at 32 x 32 x 4, 32 voxel
# channels, the released loss weights and two noisy query groups), batch 2, lr 1e-3 (as cpu-small;
# at 4e-4 the small model from random weights had learnt no class after 2 epochs, seen on the base
# method before any table was run), trained on sequence 00, validated on the refined labels of 08.
# The paper's schedule at 0.4 of its epochs (epoch_scale 0.4): 20 -> 8 epochs, the lr step
# 18 -> 8 (the last 3 epochs -> the last 1), E_w 12 -> 5, gamma 2 -> 5, the teacher's and the
# bank's horizons scaled alike (`occnl-bench list` prints every value). Sized so that Tables I-III with three seeds (123 runs) take at most 2 hours
# on 2 cores: one epoch of the demo's pack (10 frames) took 5.75 s, so a run is about 8 x 5.75 s
# + 5 s of start-up and prediction = 51 s, 123 runs about 1.75 h (the measured time is in
# docs/benchmark.md once run). Not the paper's data, backbone widths, images or grid: every report
# says so.
name: cpu-camera
description: synthetic default, ProtoOcc small preset at 64 x 64 x 8, 8 epochs, 2 CPU cores
trainer_config: protoocc-small.yaml
overrides:
  train: {validate_every: 0, lr: 0.001}   # the runner scores the final model itself
schedule: {epochs: 20, lr_steps: [18], ema_horizon_epochs: 4.1667}   # paper units
epoch_scale: 0.4
device: cpu
method_defaults:
  dpr-occ: {warmup_epochs: 12, gamma: 2, proto_horizon_epochs: 0.41667}   # paper units
seeds: [1, 2, 3]                 # every row three times; the report gives means and t-intervals
scheduler: {cpus: 2, memory: 4G, time: "01:00:00"}   # per run (occnl-bench plan); about 1 min each here
data_note: the camera model (ProtoOcc, ResNet-18 at a small width, random init) on a coarse grid (the pack grid / 4) and few frames; on the synthetic default, not SemanticKITTI
