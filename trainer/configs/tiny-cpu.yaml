# A tiny CPU configuration for tests and the demo: LMSCNet single-scale on the pack grid coarsened
# 4x (256 x 256 x 32 -> 64 x 64 x 8), a few epochs. Not a reproduction of the paper.
name: tiny-cpu
model:
  name: lmscnet
  heads: single
data:
  train_variant: asym-50     # pack variant of the training targets
  train_sequences: [0]
  valid_variant: refined     # evaluation is always on the refined labels
  valid_sequences: [8]
  downsample: 4
  label_downscale: monoscene # coarse predictions are upsampled to the pack grid for scoring: a block
                             # is occupied only if > 5 % of it is (LMSCNet's rule: any voxel)
  flip: true
  workers: 1
train:
  epochs: 8
  batch_size: 2
  lr: 0.004
  weight_decay: 0.0
  lr_steps: [7]
  lr_gamma: 0.1
  grad_clip: 5.0
  ema_momentum: 0.9
  ema_ramp: false            # true: d_t = min(d, 1 - 1 / (t + 1)), Mean Teacher's ramp
  ema_buffers: copy          # the teacher's BatchNorm statistics: copy | average (before #28)
  seed: 1
  validate_every: 1
loss:
  class_weights: pack        # 1 / ln(count + 0.001) from the training variant's own counts
  sem_scal: true
  geo_scal: true
method:
  name: base                 # L_base; occnl-train --method dpr-occ|agce|anl|jal|vbl|sntd swaps it
