# The paper's push from below on our 8-joint arm, while a kernel trajectory that is never updated
# is tracked (as the paper ran it; mirrors paper_push_below.yaml). Push: 10 N, 0.5-2.6 s.
name: arm8_push_below
description: 8-joint arm, one kernel trajectory (not re-anchored), push from below
duration_s: 3.0
arm:
  model: ../models/arm8_8dof.urdf
  q0_rad: [0.0, 0.3, -0.3, 0.55, -0.05, -1.1, 0.3, -0.6]   # kernel-drake choose-start-arm8; models/README.md
kernel:
  independent_joints: [joint3, joint8]   # n - 6 = 2 kernel parameters: upper-arm roll, added tool joint
  rate_rad_per_s: [0.25876, -0.25876]    # the paper arm's calibrated q7 rate; senses: choose_start_arm8.py
  period_s: 0.0
  anchor: planned
pushes:
  - direction: below
    peak_N: 10.0
    start_s: 0.5
    rise_s: 0.3
    hold_s: 1.5
    fall_s: 0.3
