# The methods benchmark on the synthetic default (benchmark/perf/methods_asym90.sh, the demo's step
# 8, and the cpu-small profile, which resolves to these values): LMSCNet-SS on the pack grid
# coarsened 4x (64 x 64 x 8), trained on the 90 % noisy labels of 00, validated on the refined
# labels of 08. The schedule is the paper's at twice its epochs (issue #28; docs/training.md
# "Schedules"): 40 epochs (20), lr x0.1 from epoch 35 (18: the last 3 of 20 -> the last 6 of 40),
# DPR-Occ's warm-up 24 epochs (12), K down by 1 an epoch (2), and both averaging horizons twice the
# paper's in epochs: the EMA teacher's 8.33 epochs (d = 0.999 is 1,000 steps, 4.17 of the paper's
# 240-step epochs) and the prototype bank's 0.83 (0.01 a step: 100 steps). L_base's CE carries
# ProtoOcc's weight 10 for every method; the robust terms weigh 1 (the paper's sum). The teacher
# copies the student's BatchNorm statistics and ramps its momentum from the first step (Mean
# Teacher), so it is a trained model when the robust stage starts. Not a reproduction of the
# paper: see docs/training.md "Behaviour".
name: cpu-methods
model:
  name: lmscnet
  heads: single
data:
  train_variant: asym-90
  train_sequences: [0]
  valid_variant: refined
  valid_sequences: [8]
  downsample: 4
  label_downscale: monoscene
  flip: true
  workers: 1
train:
  epochs: 40
  batch_size: 2
  lr: 0.001
  weight_decay: 0.0
  lr_steps: [35]
  lr_gamma: 0.1
  grad_clip: 5.0
  ema_momentum: 0.97         # unused while ema_horizon_epochs > 0
  ema_ramp: true             # d_t = min(d, 1 - 1 / (t + 1)), Mean Teacher's ramp
  ema_horizon_epochs: 8.3334 # d = 1 - 1 / (8.33 x steps per epoch)
  ema_buffers: copy          # copy | average (before issue #28)
  seed: 1
  validate_every: 10
loss:
  class_weights: pack
  sem_scal: true
  geo_scal: true
  ce_weight: 10.0
method:
  name: dpr-occ
  warmup_epochs: 24
  gamma: 1
  proto_horizon_epochs: 0.83334
