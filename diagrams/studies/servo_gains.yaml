# How do the servo's bandwidth and damping change the frontal push's deviation? A 5 × 3 grid:
# bandwidth 10-80 rad/s (in ratio) against damping ratio 0.5-1.5.
name: servo_gains
description: Servo bandwidth (10-80 rad/s) against damping ratio (0.5-1.5), frontal push
base: ../paper_frontal_push.yaml
mode: grid
axes:
  - field: servo.bandwidth_rad_per_s
    logrange: {start: 10.0, stop: 80.0, num: 5}
  - field: servo.damping_ratio
    range: {start: 0.5, stop: 1.5, num: 3}
metrics:
  - measured.orientation_error_rad.max
  - deviation.orientation_rad.max
  - tracking_error_rad.rms
