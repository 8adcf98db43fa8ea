# Ours, beyond the paper: the force-aware kernel law on the 8-joint arm (a 2-D kernel: the rates
# of joint3 and joint8 follow the 2-D gradient of the torque margin). A push from below ramped to
# 1.5 × the start posture's static limit (108.9 N, effort limits of models/arm8_8dof.urdf), held
# by self-motion to a posture whose static limit is ~230 N. Compare: kernel-drake force-aware.
# The start: the same seeded static search as diagrams/force_aware_push.yaml, on this arm.
name: force_aware_push_arm8
description: 8-joint arm, push from below ramped to 1.5 × the start's static limit, force-aware law
duration_s: 7.0
arm:
  model: ../models/arm8_8dof.urdf
  q0_rad: [0.09, 0.64, -0.11, 0.64, 0.93, -0.98, -0.13, -1.67]
kernel:
  law: force_aware
  independent_joints: [joint3, joint8]
  rate_rad_per_s: [0.5, 0.5]   # caps on |q̇3|, |q̇8|
  period_s: 0.05
  anchor: planned
  manifold_iterations: 1
servo:
  force_feedforward: last_link
pushes:
  - direction: below
    peak_N: 163.3            # 1.5 × 108.9 N
    start_s: 0.5
    rise_s: 5.0
    hold_s: 1.5
    fall_s: 0.0
