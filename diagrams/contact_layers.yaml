# Contact task across layers (the paper's "variable density"): the press's plate made a block of two
# layers, a soft 2 mm layer (1e4 N/m) on a stiff one (1e5 N/m, 10x; Drake sees two stacked boxes, each
# with its ProximityProperties, and the tip presses both past 2 mm: the block's stiffness under the tip
# goes from ~1e4 to ~1.1e5 N/m). The tip approaches at 10 mm/s, presses 15 N in the soft layer (1.5 mm),
# then a ramp to 25 N at 5 N/s crosses into the stiff layer at ~20 N. The adaptive force law (the
# stiffness it measures normalizes the feed; kernel_drake.systems.force_task) keeps the force within
# 5 % of the desired across the change; the paper's kernel self-motion runs.
name: contact_layers
description: Press a layered block across a 10x stiffness change
duration_s: 3.3
plant:
  time_step: 0.001
  discrete_contact_approximation: sap
  contact_model: point
contact:
  bodies:
    - name: plate
      size_m: [0.1, 0.1, 0.01]
      xyz_m: [0.422552, -0.020297, 0.126022]
      rpy_deg: [85.019, 0.0, -98.5911]
      layers:
        - thickness_m: 0.002
          material: {point_stiffness_N_per_m: 1.0e4, relaxation_time_s: 0.01}
        - thickness_m: 0.008
          material: {point_stiffness_N_per_m: 1.0e5, relaxation_time_s: 0.01}
  tool_tip:
    radius_m: 0.005
    offset_m: [0.0, 0.0, 0.0]
kernel:
  period_s: 0.01
  anchor: planned
task:
  approach_speed_m_per_s: 0.01
  contact_threshold_N: 1.0
  force_law: adaptive  # the stiffness-normalized law (kernel_drake.systems.force_task)
  force_guard_N: 0.5  # the feed stops between anchors once the force exceeds the desired by 0.5 N (a stiffer layer)
  max_feed_m_per_s: 0.02
  phases:
    - {force_N: 15.0, ramp_s: 0.4, hold_s: 0.3}
    - {force_N: 25.0, ramp_s: 2.0, hold_s: 0.3}
