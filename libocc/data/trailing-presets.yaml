# The dynamic-trailing presets of the OccNL benchmark (paper III-C, shared/spec/protocol.md).
# past / future: scans fused into the labels around the anchor scan; dilate: steps of 6-connected
# dilation of the dynamic (raw 252-259) voxels into neighbouring empty voxels.
mild:                    # what SemanticKITTI released: current + 70 future scans
  past: 0
  future: 70
  dilate: 0
moderate:                # 70 past + current + 70 future scans
  past: 70
  future: 70
  dilate: 0
severe:                  # moderate, then one dilation step
  past: 70
  future: 70
  dilate: 1
