# Table III of the paper: the same six methods on the mild / moderate / severe trailing variants
# (70 future scans; 70 past + 70 future; moderate + one dilation step).
table: III
title: Six methods under dynamic trailing noise
layout: classes
columns: [noise level, method]
rows:
  - {id: trail-mild/agce, cells: ["Mild", "AGCE"], variant: trail-mild, method: agce}
  - {id: trail-mild/anl, cells: ["Mild", "ANL"], variant: trail-mild, method: anl}
  - {id: trail-mild/jal, cells: ["Mild", "JAL"], variant: trail-mild, method: jal}
  - {id: trail-mild/vbl, cells: ["Mild", "VBL"], variant: trail-mild, method: vbl}
  - {id: trail-mild/sntd, cells: ["Mild", "SNTD"], variant: trail-mild, method: sntd}
  - {id: trail-mild/dpr-occ, cells: ["Mild", "Ours (DPR-Occ)"], variant: trail-mild, method: dpr-occ}
  - {id: trail-moderate/agce, cells: ["Moderate", "AGCE"], variant: trail-moderate, method: agce}
  - {id: trail-moderate/anl, cells: ["Moderate", "ANL"], variant: trail-moderate, method: anl}
  - {id: trail-moderate/jal, cells: ["Moderate", "JAL"], variant: trail-moderate, method: jal}
  - {id: trail-moderate/vbl, cells: ["Moderate", "VBL"], variant: trail-moderate, method: vbl}
  - {id: trail-moderate/sntd, cells: ["Moderate", "SNTD"], variant: trail-moderate, method: sntd}
  - {id: trail-moderate/dpr-occ, cells: ["Moderate", "Ours (DPR-Occ)"], variant: trail-moderate, method: dpr-occ}
  - {id: trail-severe/agce, cells: ["Severe", "AGCE"], variant: trail-severe, method: agce}
  - {id: trail-severe/anl, cells: ["Severe", "ANL"], variant: trail-severe, method: anl}
  - {id: trail-severe/jal, cells: ["Severe", "JAL"], variant: trail-severe, method: jal}
  - {id: trail-severe/vbl, cells: ["Severe", "VBL"], variant: trail-severe, method: vbl}
  - {id: trail-severe/sntd, cells: ["Severe", "SNTD"], variant: trail-severe, method: sntd}
  - {id: trail-severe/dpr-occ, cells: ["Severe", "Ours (DPR-Occ)"], variant: trail-severe, method: dpr-occ}
