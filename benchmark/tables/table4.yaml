# Table IV of the paper: DPR-Occ's warm-up length E_w at 70 % noise. E_w is in the paper's epochs
# (of 20); a profile with another number of epochs scales it (`epoch_scale`, docs/benchmark.md).
table: IV
title: Ablation of E_w at 70 % noise
layout: summary
columns: [E_w]
rows:
  - {id: ew-6, cells: ["6"], variant: asym-70, method: dpr-occ, overrides: {warmup_epochs: 6}}
  - {id: ew-8, cells: ["8"], variant: asym-70, method: dpr-occ, overrides: {warmup_epochs: 8}}
  - {id: ew-10, cells: ["10"], variant: asym-70, method: dpr-occ, overrides: {warmup_epochs: 10}}
  - {id: ew-12, cells: ["12"], variant: asym-70, method: dpr-occ, overrides: {warmup_epochs: 12}}
  - {id: ew-14, cells: ["14"], variant: asym-70, method: dpr-occ, overrides: {warmup_epochs: 14}}
  - {id: ew-16, cells: ["16"], variant: asym-70, method: dpr-occ, overrides: {warmup_epochs: 16}}
  - {id: ew-18, cells: ["18"], variant: asym-70, method: dpr-occ, overrides: {warmup_epochs: 18}}
