# ProtoOcc at the small CPU preset (issue #30): ResNet-18 with a 32-channel stem, 320 x 96
# images, the training grid the pack's coarsened 4x (256 x 256 x 32 -> 64 x 64 x 8; the splat and
# the dual-branch encoder at 32 x 32 x 4), 32-channel voxel features, the released loss weights.
# For tests and the cpu-camera profile: not a reproduction of the paper (trainer/configs/
# protoocc-paper.yaml is).
name: protoocc-small
model:
  name: protoocc
data:
  train_variant: asym-50
  train_sequences: [0]
  valid_variant: refined
  valid_sequences: [8]
  downsample: 4
  label_downscale: monoscene   # the pack grid -> the training grid (ProtoOcc's own x2 rule then
                               # gives the voxel head's labels)
  workers: 2
train:
  epochs: 8
  batch_size: 2
  lr: 0.0004
  weight_decay: 0.01
  lr_steps: [7]
  lr_gamma: 0.1
  grad_clip: 35.0
  ema_momentum: 0.99
  seed: 1
  validate_every: 1
loss:
  class_weights: none          # the voxel head's CE is unweighted, as released
  ce_weight: 10.0
  sem_scal: true
  geo_scal: true
camera:
  enabled: true
  width: 320
  height: 96
protoocc:
  image_backbone: resnet18
  image_width: 32
  neck_channels: 64
  context: 32
  voxel_channels: 32
  proto_dims: 32
  convnext_blocks: 1
  noisy_groups: 2
  query_points: 4096
method:
  name: base
