# Issue 18, the paper's application: drilling through bone-like layers (cortical - cancellous -
# cortical, 2 + 8 + 2 mm) with the tool's axis held. The feed (1 mm/s along the tool's x axis,
# SF_p0) and the paper's kernel self-motion (online projected anchors, every 10 ms) in one trajectory
# source (kernel_drake.systems.feed_source); the resistance of kernel_drake.systems.drilling (2.5 mm drill,
# 1000 rpm). The feed travels standoff 1 mm + stack 12 mm + overtravel 1 mm from 0.2 s: it ends at 14.2 s.
name: drill_projected
description: Drilling cortical-cancellous-cortical bone, feed in SF_p0, kernel self-motion with online projected anchors
duration_s: 15.0
kernel:
  rate_rad_per_s: [0.05]  # q7; slower than the paper's 0.259 rad/s: 15 s of self-motion stay inside the joint limits
  period_s: 0.01
  anchor: projected  # online: the part of the measured deflection in SF_0 is accepted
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
