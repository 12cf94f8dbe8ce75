# The paper's reference configuration (paper IV-B; shared/spec/protocol.md "Training") on its
# model: ProtoOcc with the ResNet-50 image backbone the paper states (trainer/configs/
# protoocc-paper.yaml: the released widths, 384 x 1280 images, the full 256 x 256 x 32 grid),
# train 00-07, 09, 10 (3,834 frames), valid 08 refined, 20 epochs, batch 16, AdamW lr 4e-4 x0.1 at
# epoch 18, EMA 0.999, DPR-Occ with the paper's defaults. Needs a GPU, the real SemanticKITTI with
# image_2, and ImageNet weights (resnet50-imagenet.pt from scripts/export_resnet50.py).
# The LiDAR model of earlier rounds at this scale: trainer/configs/paper-reference.yaml.
name: paper
description: the paper's model (ProtoOcc, ResNet-50) and configuration at full resolution (GPU)
trainer_config: protoocc-paper.yaml
schedule: {epochs: 20, lr_steps: [18]}   # the paper's (IV-B)
epoch_scale: 1.0                 # the paper's epochs
device: cuda
method_defaults:
  dpr-occ: {warmup_epochs: 12, gamma: 2}
seeds: [1, 2, 3]                 # every row three times (each a run); the report gives t-intervals
scheduler: {cpus: 8, memory: 64G, time: "48:00:00", gpus: 1}   # per run (occnl-bench plan)
data_note: ProtoOcc with ResNet-50 (the paper's backbone; the released code uses EfficientNet-B7) at the full 256 x 256 x 32 grid, on the pack's data
