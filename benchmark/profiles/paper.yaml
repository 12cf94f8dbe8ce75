# The paper's reference configuration (shared/spec/protocol.md "Training"): LMSCNet-SS at the full
# 256 x 256 x 32 grid, train 00-07, 09, 10 (3,834 frames), valid 08 refined, 20 epochs, batch 16,
# AdamW lr 4e-4 x0.1 at epoch 18, EMA 0.999, DPR-Occ with the paper's defaults. Needs a GPU (a
# full-resolution CPU step takes about a minute) and the real SemanticKITTI.
name: paper
description: the paper's reference configuration at full resolution (GPU)
trainer_config: paper-reference.yaml
schedule: {epochs: 20, lr_steps: [18]}   # the paper's (IV-B)
epoch_scale: 1.0                 # the paper's epochs
device: cuda
method_defaults:
  dpr-occ: {warmup_epochs: 12, gamma: 2}
seeds: [1, 2, 3]                 # every row three times (each a run); the report gives t-intervals
scheduler: {cpus: 8, memory: 32G, time: "24:00:00", gpus: 1}   # per run (occnl-bench plan)
data_note: the pack's data at the full 256 x 256 x 32 grid (LMSCNet-SS, not the paper's ProtoOcc)
