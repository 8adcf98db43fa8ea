# The press (contact_press.yaml) on the 8-joint arm (models/arm8_8dof.urdf, its start of arm8_frontal_push.yaml):
# the plate's face 2 mm ahead of the tip at the start, across the tool's x axis a_W = [0.68348, -0.72093, 0.11455]:
# centre = tool point + 12 mm a_W, its z axis -a_W. 20 N, then a step to 40 N, the kernel self-motion running.
name: contact_press_arm8
description: Press a plate with 20 N then 40 N on arm8, kernel self-motion running
duration_s: 1.8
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
      size_m: [0.1, 0.1, 0.01]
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
kernel:
  independent_joints: [joint3, joint8]
  rate_rad_per_s: [0.25876, -0.25876]
  period_s: 0.01
  anchor: planned
task:
  approach_speed_m_per_s: 0.01
  contact_threshold_N: 1.0
  force_gain_m_per_s_per_N: 0.0002  # K_f: K_f k T = 0.2 with the plate's 1e5 N/m and T = 10 ms
  max_feed_m_per_s: 0.02
  phases:
    - {force_N: 20.0, ramp_s: 0.1, hold_s: 0.7}
    - {force_N: 40.0, ramp_s: 0.0, hold_s: 0.7}
