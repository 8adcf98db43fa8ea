# The slide (contact_slide.yaml) on the 8-joint arm (models/arm8_8dof.urdf, its start of arm8_frontal_push.yaml):
# 15 N while sliding 50 mm along the plate at 10 mm/s (direction W y projected on the plate),
# the servo's force feedforward on every joint (last_link), the self-motion at 0.1 rad/s.
name: contact_slide_arm8
description: Press a plate with 15 N while sliding 50 mm along it at 10 mm/s on arm8
duration_s: 6.4
arm:
  model: ../models/arm8_8dof.urdf
  q0_rad: [0.0, 0.3, -0.3, 0.55, -0.05, -1.1, 0.3, -0.6]
plant:
  time_step: 0.001
  discrete_contact_approximation: sap
  contact_model: point
contact:
  bodies:
    - name: plate
      size_m: [0.2, 0.2, 0.01]
      xyz_m: [0.51007, -0.187205, 0.368494]
      rpy_deg: [96.5778, 0.0, -136.5274]
      material:
        point_stiffness_N_per_m: 1.0e5
        relaxation_time_s: 0.01
        static_friction: 0.5
        dynamic_friction: 0.5
  tool_tip:
    radius_m: 0.005
    offset_m: [0.0, 0.0, 0.0]
servo:
  force_feedforward: last_link
kernel:
  independent_joints: [joint3, joint8]
  rate_rad_per_s: [0.1, -0.1]
  period_s: 0.01
  anchor: planned
task:
  approach_speed_m_per_s: 0.01
  contact_threshold_N: 1.0
  force_gain_m_per_s_per_N: 0.0002  # K_f: K_f k T = 0.2 with the plate's 1e5 N/m and T = 10 ms
  max_feed_m_per_s: 0.02
  phases:
    - {force_N: 15.0, ramp_s: 0.1, hold_s: 5.9}
  slide: {direction_W: [0.0, 1.0, 0.0], distance_m: 0.05, speed_m_per_s: 0.01, start_s: 0.4, ramp_s: 0.2}
