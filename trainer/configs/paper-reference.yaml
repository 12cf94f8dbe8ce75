# The paper's reference training configuration (paper IV-B; shared/spec/protocol.md) with LMSCNet
# as the backbone at full resolution: 20 epochs, batch 16, AdamW lr 4e-4 decayed x0.1 at epoch 18,
# EMA momentum 0.999 every iteration, and DPR-Occ with the paper's defaults (E_w 12, K 9 -> 2 by 2,
# tau_s 3, both evidence sources, all three components). The loss balance is ProtoOcc's: the CE of
# L_base weighs 10, the robust terms 1 (docs/training.md "Loss balance"). The teacher copies the
# student's BatchNorm statistics and ramps d from the first step (ProtoOcc's own EMA ramps too and
# starts from a trained checkpoint). Needs a GPU (a full-resolution CPU step takes about a minute).
name: paper-reference
model:
  name: lmscnet
  heads: single
  head_width: 8              # LMSCNet's; the prototypes' dimension (ProtoOcc uses 32)
data:
  train_variant: asym-50
  train_sequences: [0, 1, 2, 3, 4, 5, 6, 7, 9, 10]
  valid_variant: refined
  valid_sequences: [8]
  downsample: 1
  label_downscale: lmscnet   # only used by multi-scale heads at full resolution
  flip: true
  workers: 4
train:
  epochs: 20
  batch_size: 16
  lr: 0.0004
  weight_decay: 0.0
  lr_steps: [18]
  lr_gamma: 0.1
  grad_clip: 5.0
  ema_momentum: 0.999
  ema_ramp: true             # d_t = min(d, 1 - 1 / (t + 1)), Mean Teacher's ramp
  ema_horizon_epochs: 0      # 0: ema_momentum per step
  ema_buffers: copy          # copy | average (before issue #28)
  seed: 1
  validate_every: 1
loss:
  class_weights: pack
  sem_scal: false
  geo_scal: false
  ce_weight: 10.0            # ProtoOcc's voxel CE weight
method:
  name: dpr-occ
  warmup_epochs: 12
  k_schedule: linear
  k_start: 9
  k_end: 2
  gamma: 2
  k_fixed: 5
  evidence: both
  components: [pll, nl, sntd]
  tau: 3.0
  proto_momentum: 0.01
  proto_assign: margin
  proto_margin: 0.1
  proto_mix: 0.5
  proto_warmup: true
  proto_horizon_epochs: 0    # 0: proto_momentum per step
  proto_topk: valid          # the prototype top-K among classes that have a prototype
  nl_form: logsumexp
  robust_weight: 1.0
