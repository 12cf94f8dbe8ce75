# Table I of the paper: the base method (standard training, L_base) under occupancy-asymmetric
# noise of rate 0-90 %. A row names the method, its overrides and the training variant (a variant
# of benchmark/packs/occnl-v1.yaml); everything else comes from the profile. Row ids are the keys
# of benchmark/reference/paper.yaml.
table: I
title: Standard training under occupancy-asymmetric voxel noise
layout: classes          # classes: IoU, mIoU and the 19 per-class IoUs; summary: IoU and mIoU
columns: [noise rate]
rows:
  - {id: asym-0, cells: ["0 %"], variant: asym-0, method: base}
  - {id: asym-20, cells: ["20 %"], variant: asym-20, method: base}
  - {id: asym-50, cells: ["50 %"], variant: asym-50, method: base}
  - {id: asym-70, cells: ["70 %"], variant: asym-70, method: base}
  - {id: asym-90, cells: ["90 %"], variant: asym-90, method: base}
