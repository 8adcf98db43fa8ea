# Which frontal pushes does the paper's first experiment hold, with planned and with projected
# anchors? The push's peak (N) against the anchor source: 5 × 2 points of the 3 s scenario.
name: frontal_push_magnitude
description: Frontal push of 5-80 N on the paper's first experiment, planned and projected anchors
base: ../paper_frontal_push.yaml
mode: grid
axes:
  - field: pushes[0].peak_N
    values: [5.0, 10.0, 20.0, 40.0, 80.0]
  - field: kernel.anchor
    values: [planned, projected]
metrics:
  - measured.orientation_error_rad.max
  - deviation.orientation_rad.max
  - measured.position_error_mm.max_norm
  - tracking_error_rad.rms
  - torque_Nm.saturated
