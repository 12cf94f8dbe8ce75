# Seconds per row, for tests: the camera model (ProtoOcc, trainer/configs/protoocc-small.yaml) at
# a tiny width (ResNet-18 with an 8-channel stem, 160 x 64 images, 16 voxel channels) on the pack
# grid coarsened 4x, 2 epochs, 2 training frames. The paper's 20 epochs are 2 here (E_w 12 -> 1,
# so DPR-Occ's robust stage runs).
name: smoke-camera
description: tests only (the camera model, 2 epochs, 2 training frames)
trainer_config: protoocc-small.yaml
overrides:
  data: {train_sequences: [0], valid_sequences: [8], downsample: 4, max_train_frames: 2,
         workers: 1}
  train: {epochs: 2, lr_steps: [2], validate_every: 0, batch_size: 2}
  camera: {width: 160, height: 64}
  protoocc: {image_width: 8, neck_channels: 16, context: 8, voxel_channels: 16, proto_dims: 8,
             convnext_blocks: 1, query_points: 512}
epoch_scale: 0.1
device: cpu
method_defaults:
  dpr-occ: {warmup_epochs: 12}
scheduler: {cpus: 1, memory: 2G, time: "00:10:00"}   # per run (occnl-bench plan)
data_note: a smoke test of the camera model, not a result
