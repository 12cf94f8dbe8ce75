# Table VI of the paper: which evidence builds DPR-Occ's candidate sets at 70 % noise: the EMA
# teacher's Top-K predictions, the feature-prototype similarities, or both.
table: VI
title: Ablation of dual-source evidence at 70 % noise
layout: summary
columns: [EMA-Pred, EMA-Proto]
rows:
  - {id: pred, cells: ["yes", ""], variant: asym-70, method: dpr-occ, overrides: {evidence: pred}}
  - {id: proto, cells: ["", "yes"], variant: asym-70, method: dpr-occ, overrides: {evidence: proto}}
  - {id: both, cells: ["yes", "yes"], variant: asym-70, method: dpr-occ, overrides: {evidence: both}}
