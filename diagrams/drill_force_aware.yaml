# Issue 18, the paper's application: drilling through bone-like layers (cortical - cancellous -
# cortical, 2 + 8 + 2 mm) with the tool's axis held. The feed (1 mm/s along the tool's x axis,
# SF_p0) and the force-aware law's kernel self-motion (issue 16, kernel_drake.kinematics.force_aware: rates up the
# torque margin's gradient under the measured wrench, thrust included; capped at 0.05 rad/s), planned
# anchors every 10 ms, in one trajectory source (kernel_drake.systems.feed_source.ForceAwareFeedSource); the
# resistance of kernel_drake.systems.drilling (2.5 mm drill, 1000 rpm). The feed ends at 14.2 s.
name: drill_force_aware
description: Drilling cortical-cancellous-cortical bone, feed in SF_p0, force-aware kernel self-motion
duration_s: 15.0
kernel:
  law: force_aware
  rate_rad_per_s: [0.05]  # q7's cap |ω| (the force-aware law's rates are capped at it)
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
