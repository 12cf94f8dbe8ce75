# Table V of the paper: DPR-Occ's K schedule at 50 and 70 % noise: the linear schedule of Eq.
# (dynamic K), K fixed at 2, 5 or 9, and K drawn at random per epoch. Rows in the paper's order.
table: V
title: Ablation of dynamic-K scheduling at 50 and 70 % noise
layout: summary
columns: [noise rate, strategy]
rows:
  - {id: asym-70/linear, cells: ["70 %", "Linear"], variant: asym-70, method: dpr-occ, overrides: {k_schedule: linear}}
  - {id: asym-70/fixed-2, cells: ["70 %", "Fixed 2"], variant: asym-70, method: dpr-occ, overrides: {k_schedule: fixed, k_fixed: 2}}
  - {id: asym-70/fixed-5, cells: ["70 %", "Fixed 5"], variant: asym-70, method: dpr-occ, overrides: {k_schedule: fixed, k_fixed: 5}}
  - {id: asym-70/random, cells: ["70 %", "Random"], variant: asym-70, method: dpr-occ, overrides: {k_schedule: random}}
  - {id: asym-70/fixed-9, cells: ["70 %", "Fixed 9"], variant: asym-70, method: dpr-occ, overrides: {k_schedule: fixed, k_fixed: 9}}
  - {id: asym-50/fixed-9, cells: ["50 %", "Fixed 9"], variant: asym-50, method: dpr-occ, overrides: {k_schedule: fixed, k_fixed: 9}}
  - {id: asym-50/linear, cells: ["50 %", "Linear"], variant: asym-50, method: dpr-occ, overrides: {k_schedule: linear}}
