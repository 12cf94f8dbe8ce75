# Table II of the paper: the five adapted baselines and DPR-Occ at 50 / 70 / 90 % asymmetric noise.
# Each method runs with its defaults (docs/training.md) unless the profile sets others.
table: II
title: Six methods under occupancy-asymmetric voxel noise
layout: classes
columns: [noise rate, method]
rows:
  - {id: asym-50/agce, cells: ["50 %", "AGCE"], variant: asym-50, method: agce}
  - {id: asym-50/anl, cells: ["50 %", "ANL"], variant: asym-50, method: anl}
  - {id: asym-50/jal, cells: ["50 %", "JAL"], variant: asym-50, method: jal}
  - {id: asym-50/vbl, cells: ["50 %", "VBL"], variant: asym-50, method: vbl}
  - {id: asym-50/sntd, cells: ["50 %", "SNTD"], variant: asym-50, method: sntd}
  - {id: asym-50/dpr-occ, cells: ["50 %", "Ours (DPR-Occ)"], variant: asym-50, method: dpr-occ}
  - {id: asym-70/agce, cells: ["70 %", "AGCE"], variant: asym-70, method: agce}
  - {id: asym-70/anl, cells: ["70 %", "ANL"], variant: asym-70, method: anl}
  - {id: asym-70/jal, cells: ["70 %", "JAL"], variant: asym-70, method: jal}
  - {id: asym-70/vbl, cells: ["70 %", "VBL"], variant: asym-70, method: vbl}
  - {id: asym-70/sntd, cells: ["70 %", "SNTD"], variant: asym-70, method: sntd}
  - {id: asym-70/dpr-occ, cells: ["70 %", "Ours (DPR-Occ)"], variant: asym-70, method: dpr-occ}
  - {id: asym-90/agce, cells: ["90 %", "AGCE"], variant: asym-90, method: agce}
  - {id: asym-90/anl, cells: ["90 %", "ANL"], variant: asym-90, method: anl}
  - {id: asym-90/jal, cells: ["90 %", "JAL"], variant: asym-90, method: jal}
  - {id: asym-90/vbl, cells: ["90 %", "VBL"], variant: asym-90, method: vbl}
  - {id: asym-90/sntd, cells: ["90 %", "SNTD"], variant: asym-90, method: sntd}
  - {id: asym-90/dpr-occ, cells: ["90 %", "Ours (DPR-Occ)"], variant: asym-90, method: dpr-occ}
