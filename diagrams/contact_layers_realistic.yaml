# The realistic-hardware variant of contact_layers.yaml (hardware: {profile: realistic}: the drives, encoders,
# sensor imperfections and model error drawn from published ranges; models/README.md), with the servo's
# friction feed-forward and the sensor's tare of contact_press_realistic.yaml, otherwise the same.
name: contact_layers_realistic
description: Press a layered block across a 10x stiffness change (realistic hardware)
duration_s: 3.3
hardware: {profile: realistic}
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
servo:
  friction_feedforward: true  # the profile's joint friction at the desired rates (docs/contact.md)
kernel:
  period_s: 0.01
  anchor: planned
task:
  approach_speed_m_per_s: 0.01
  contact_threshold_N: 1.0
  force_law: adaptive  # the stiffness-normalized law (kernel_drake.systems.force_task)
  force_guard_N: 0.5  # the feed stops between anchors once the force exceeds the desired by 0.5 N (a stiffer layer)
  max_feed_m_per_s: 0.02
  tare_s: 0.1  # the sensor zeroed over the approach's first 0.1 s (kernel_drake.systems.force_task)
  tangential_integral_gain_per_s: 20.0  # integral action on the tool point's tangential error (docs/contact.md)
  phases:
    - {force_N: 15.0, ramp_s: 0.4, hold_s: 0.3}
    - {force_N: 25.0, ramp_s: 2.0, hold_s: 0.3}
