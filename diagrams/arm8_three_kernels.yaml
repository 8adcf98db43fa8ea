# The paper's second experiment on our 8-joint arm: system (3) updated every 1 s with the current
# (theoretical) joint values: three connected kernel trajectories over 3 s, no external force.
# Mirrors paper_three_kernels.yaml.
name: arm8_three_kernels
description: 8-joint arm, three kernel trajectories (re-anchored every 1 s), no push
duration_s: 3.0
arm:
  model: ../models/arm8_8dof.urdf
  q0_rad: [0.0, 0.3, -0.3, 0.55, -0.05, -1.1, 0.3, -0.6]   # kernel-drake choose-start-arm8; models/README.md
kernel:
  independent_joints: [joint3, joint8]   # n - 6 = 2 kernel parameters: upper-arm roll, added tool joint
  rate_rad_per_s: [0.25876, -0.25876]    # the paper arm's calibrated q7 rate; senses: choose_start_arm8.py
  period_s: 1.0
  anchor: planned
pushes: []
