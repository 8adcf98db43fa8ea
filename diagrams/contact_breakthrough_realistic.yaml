# The realistic-hardware variant of contact_breakthrough.yaml (hardware: {profile: realistic}: the drives, encoders,
# sensor imperfections and model error drawn from published ranges; models/README.md), with the servo's
# friction feed-forward and the sensor's tare of contact_press_realistic.yaml, otherwise the same.
name: contact_breakthrough_realistic
description: Press a plate that gives way at 30 N; the task stops feeding when the force is lost (realistic hardware)
duration_s: 1.7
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
      material:
        point_stiffness_N_per_m: 1.0e5
        relaxation_time_s: 0.01
        static_friction: 0.5
        dynamic_friction: 0.5
      breakaway_force_N: 30.0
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
  force_gain_m_per_s_per_N: 0.0002  # K_f: K_f k T = 0.2 with the plate's 1e5 N/m and T = 10 ms
  max_feed_m_per_s: 0.02
  tare_s: 0.1  # the sensor zeroed over the approach's first 0.1 s (kernel_drake.systems.force_task)
  tangential_integral_gain_per_s: 20.0  # integral action on the tool point's tangential error (docs/contact.md)
  phases:
    - {force_N: 20.0, ramp_s: 0.1, hold_s: 0.5}
    - {force_N: 40.0, ramp_s: 0.5, hold_s: 0.3}
