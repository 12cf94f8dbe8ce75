# The paper's model and schedule (paper IV-B; shared/spec/protoocc.md): ProtoOcc with the ResNet-50
# image backbone the paper states (the released SemanticKITTI config uses EfficientNet-B7, not
# built here), the released widths, 384 x 1280 images, the full 256 x 256 x 32 grid (the splat and
# the encoder at 128 x 128 x 16), the released loss weights (voxel CE and Lovasz x10, scal x1,
# query class x2, mask and dice x5, depth x1, two noisy query groups), AdamW lr 4e-4 (x0.1 at
# epoch 18), weight decay 0.01, gradient clip 35, EMA 0.999, DPR-Occ with the paper's defaults.
# Batch 16 a step: 4 per process x 4 accumulated (one GPU); with N processes set accumulate to
# 4 / N. Needs a GPU, the real SemanticKITTI with its image_2 (data_odometry_color), and ImageNet
# weights: scripts/export_resnet50.py --out resnet50-imagenet.pt (where there is internet), run
# from the directory occnl-train runs in, or an absolute path below.
name: protoocc-paper
model:
  name: protoocc
data:
  train_variant: asym-50
  train_sequences: [0, 1, 2, 3, 4, 5, 6, 7, 9, 10]
  valid_variant: refined
  valid_sequences: [8]
  downsample: 1
  label_downscale: lmscnet   # unused at downsample 1 (the voxel head has ProtoOcc's own x2 rule)
  flip: true                 # unused by camera models (their flips are camera.bda_flip)
  workers: 4
train:
  epochs: 20
  batch_size: 4
  accumulate: 4
  lr: 0.0004
  weight_decay: 0.01
  lr_steps: [18]
  lr_gamma: 0.1
  grad_clip: 35.0
  ema_momentum: 0.999
  ema_ramp: true
  ema_horizon_epochs: 0
  ema_buffers: copy
  seed: 1
  validate_every: 1
loss:
  class_weights: none        # the released voxel CE is unweighted
  sem_scal: true
  geo_scal: true
  ce_weight: 10.0
camera:
  enabled: true              # 384 x 1280, ProtoOcc's augmentation, 112 depth bins over [2, 58) m
protoocc:
  image_backbone: resnet50
  image_width: 64
  neck_channels: 512
  context: 80
  voxel_channels: 80
  proto_dims: 32
  convnext_blocks: 2
  noisy_groups: 2
  query_points: 50176
  image_weights: resnet50-imagenet.pt
method:
  name: dpr-occ
  warmup_epochs: 12
  k_schedule: linear
  k_start: 9
  k_end: 2
  gamma: 2
  evidence: both
  components: [pll, nl, sntd]
  tau: 3.0
  proto_momentum: 0.01
  proto_mix: 0.5
