# The paper's first experiment (section 5) on our 8-joint arm (models/arm8_8dof.urdf): one kernel
# trajectory (system (3) solved once, at the start, never updated), no external force. Mirrors
# paper_single_kernel.yaml; with two kernel parameters both independent joints follow the linear law.
name: arm8_single_kernel
description: 8-joint arm, one kernel trajectory over 3 s, no push
duration_s: 3.0
arm:
  model: ../models/arm8_8dof.urdf
  q0_rad: [0.0, 0.3, -0.3, 0.55, -0.05, -1.1, 0.3, -0.6]   # kernel-drake choose-start-arm8; models/README.md
kernel:
  independent_joints: [joint3, joint8]   # n - 6 = 2 kernel parameters: upper-arm roll, added tool joint
  rate_rad_per_s: [0.25876, -0.25876]    # the paper arm's calibrated q7 rate; senses: choose_start_arm8.py
  period_s: 0.0          # never re-anchored
  anchor: planned
pushes: []
