# The paper's frontal push on our 8-joint arm: the three kernel trajectories tracked while the
# last link is pushed frontally (10 N, 0.5-2.6 s, as in paper_frontal_push.yaml).
name: arm8_frontal_push
description: 8-joint arm, three kernel trajectories, frontal push on the last link
duration_s: 3.0
arm:
  model: ../models/arm8_8dof.urdf
  q0_rad: [0.0, 0.3, -0.3, 0.55, -0.05, -1.1, 0.3, -0.6]   # kernel-drake choose-start-arm8; models/README.md
kernel:
  independent_joints: [joint3, joint8]   # n - 6 = 2 kernel parameters: upper-arm roll, added tool joint
  rate_rad_per_s: [0.25876, -0.25876]    # the paper arm's calibrated q7 rate; senses: choose_start_arm8.py
  period_s: 1.0
  anchor: planned
pushes:
  - direction: frontal
    peak_N: 10.0
    start_s: 0.5
    rise_s: 0.3
    hold_s: 1.5
    fall_s: 0.3
