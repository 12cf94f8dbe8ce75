# The methods benchmark on the synthetic default (benchmark/perf/methods_asym90.sh): LMSCNet-SS on
# the pack grid coarsened 4x (64 x 64 x 8), 15 epochs at lr 1e-3 (x0.1 from epoch 12, the stable
# CPU setting of shared/spec/protocol.md), trained on the 90 % noisy labels of 00, validated on
# the refined labels of 08. DPR-Occ's warm-up keeps the paper's share of the schedule (12 of 20
# epochs -> 9 of 15), so K runs 9, 7, 5, 3, 2, 2. Not a reproduction of the paper: see
# docs/training.md "Behaviour".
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
  epochs: 15
  batch_size: 2
  lr: 0.001
  weight_decay: 0.0
  lr_steps: [12]
  lr_gamma: 0.1
  grad_clip: 5.0
  ema_momentum: 0.99
  seed: 1
  validate_every: 5
loss:
  class_weights: pack
  sem_scal: true
  geo_scal: true
method:
  name: dpr-occ
  warmup_epochs: 9
