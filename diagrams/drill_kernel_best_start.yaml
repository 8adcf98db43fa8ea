# drill_kernel.yaml started in the posture of its self-motion that holds the drill's thrust best
# (arm.start_at: best_for_force, kernel_drake.kinematics.reach): the thrust, about 30 N in the
# cortical layers (docs/drilling.md), pushes the tool back along its x axis, -30 N x (0.985, -0.149,
# -0.087) in W at the start; the tool pose, the hole's axis and everything else are drill_kernel's,
# but the sense of the self-motion: the best posture lies at the end of the self-motion arc, joint 5
# 0.07 rad from its lower limit, and drill_kernel's sense (q7 rising) drives joint 5 into it (the
# source stops short of the limit at once, and the feed with it), so here q7 falls, away from it.
name: drill_kernel_best_start
description: Drilling cortical-cancellous-cortical bone from the best posture for the thrust, planned kernel self-motion
duration_s: 15.0
arm:
  start_at: best_for_force
  start_force_N: [-29.55, 4.46, 2.6]
kernel:
  rate_rad_per_s: [-0.05]  # q7: drill_kernel.yaml's rate, the other sense (see above)
  period_s: 0.01
  anchor: planned
drilling:
  layers:
    - {thickness_m: 0.002, material: cortical}
    - {thickness_m: 0.008, material: cancellous}
    - {thickness_m: 0.002, material: cortical}
  diameter_m: 0.0025
  spindle_rpm: 1000.0
  feed_m_per_s: 0.001
  standoff_m: 0.001
  overtravel_m: 0.001
  feed_start_s: 0.2
