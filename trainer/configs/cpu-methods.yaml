# The methods benchmark on the synthetic default (benchmark/perf/methods_asym90.sh): LMSCNet-SS on
# the pack grid coarsened 4x (64 x 64 x 8), 40 epochs at lr 1e-3 (x0.1 from epoch 32, the stable
# CPU setting of shared/spec/protocol.md), trained on the 90 % noisy labels of 00, validated on
# the refined labels of 08. The schedule keeps the paper's proportions at this scale: DPR-Occ's
# warm-up is 24 of 40 epochs (the paper's 12 of 20), and the EMA teacher's horizon 1 / (1 - d)
# about a quarter of the warm-up steps (the paper: 1,000 of 2,880; here d = 0.97: 33 of 120), so
# that the teacher has caught up with the student when the robust stage starts. K runs 9, 7, 5,
# 3, 2, ... Not a reproduction of the paper: see docs/training.md "Behaviour".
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
  lr_steps: [32]
  lr_gamma: 0.1
  grad_clip: 5.0
  ema_momentum: 0.97
  ema_ramp: false            # true: d_t = min(d, 1 - 1 / (t + 1)), Mean Teacher's ramp
  seed: 1
  validate_every: 10
loss:
  class_weights: pack
  sem_scal: true
  geo_scal: true
method:
  name: dpr-occ
  warmup_epochs: 24
