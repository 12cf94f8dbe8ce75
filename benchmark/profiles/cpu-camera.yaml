# The camera model on the synthetic default on 2 CPU cores: ProtoOcc at the small preset
# (trainer/configs/protoocc-small.yaml: ResNet-18 with a 32-channel stem from random weights,
# 320 x 96 images, the pack grid coarsened 4x to 64 x 64 x 8, the splat at 32 x 32 x 4, 32 voxel
# channels, the released loss weights and two noisy query groups), batch 2, lr 1e-3 (as cpu-small;
# at 4e-4 the small model from random weights had learnt no class after 2 epochs, seen on the base
# method before any table was run), trained on sequence 00, validated on the refined labels of 08.
# The paper's schedule at 0.8 of its epochs (epoch_scale 0.8): 20 -> 16 epochs, the lr step
# 18 -> 15, E_w 12 -> 10, gamma 2 -> 2.5, the teacher's and the bank's horizons scaled alike
# (`occnl-bench list` prints every value). Sized so that Tables I-III with three seeds (123 runs)
# take at most 2 hours on 2 cores, run as `--jobs 2` (two runs at a time, one thread each: at
# this size one thread steps faster than two, docs/training.md): a run at 0.8 is about 16 x 5.75 s
# of training + 10 s of start-up and scoring, two at a time about 123 / 2 x 1.8 min = 1.7 h.
# At first the profile was 0.4 (8 epochs, 40 optimiser steps) run one at a time; one seed of
# Table I showed that the decoder's masks do not form in 40 steps (IoU 0-4.6, mIoU ~0: nothing
# about the methods), and running two at a time doubled the runs that fit in the 2 hours, so the
# epochs were doubled before any table was run (docs/benchmark.md). Not the paper's data,
# backbone widths, images or grid: every report says so.
name: cpu-camera
description: synthetic default, ProtoOcc small preset at 64 x 64 x 8, 16 epochs, 2 CPU cores
trainer_config: protoocc-small.yaml
overrides:
  train: {validate_every: 0, lr: 0.001}   # the runner scores the final model itself
schedule: {epochs: 20, lr_steps: [18], ema_horizon_epochs: 4.1667}   # paper units
epoch_scale: 0.8
device: cpu
method_defaults:
  dpr-occ: {warmup_epochs: 12, gamma: 2, proto_horizon_epochs: 0.41667}   # paper units
seeds: [1, 2, 3]                 # every row three times; the report gives means and t-intervals
scheduler: {cpus: 2, memory: 4G, time: "01:00:00"}   # per run (occnl-bench plan); about 2 min each here
data_note: the camera model (ProtoOcc, ResNet-18 at a small width, random init) on a coarse grid (the pack grid / 4) and few frames; on the synthetic default, not SemanticKITTI
