# Seconds per row, for tests: LMSCNet-SS on the pack grid coarsened 4x, 2 epochs, 2 training
# frames. The paper's 20 epochs are 2 here (E_w 12 -> 1, so DPR-Occ's robust stage runs).
name: smoke
description: tests only (2 epochs, 2 training frames)
trainer_config: tiny-cpu.yaml
overrides:
  data: {train_sequences: [0], valid_sequences: [8], downsample: 4, max_train_frames: 2}
  train: {epochs: 2, lr_steps: [2], validate_every: 0, batch_size: 2}
epoch_scale: 0.1
device: cpu
method_defaults:
  dpr-occ: {warmup_epochs: 12}
scheduler: {cpus: 1, memory: 2G, time: "00:10:00"}   # per run (occnl-bench plan)
data_note: a smoke test, not a result
