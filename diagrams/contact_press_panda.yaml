# The press (contact_press.yaml) on a third-party arm: the Franka Panda of the example-robot-data wheel
# (the `arms` extra), its sensor weld before joint 7 and its "ready" start as in panda_frontal_push.yaml.
# The tool's x axis at the start is W's x (a_W = [1, 0, 0]); the tip (5 mm) on a probe 15 mm ahead of the
# fingertips; the plate's face 2 mm ahead of the tip, centre = tool point + 27 mm a_W, 30 mm below the
# tool point (the hand above the plate's edge), its z axis -a_W. 20 N, then a step to 40 N, the kernel self-motion on joint 7
# (0.15 rad/s: joint 1 moves 1.7 times as fast). The approach and the self-motion start from rest over 0.2 s
# (task.start_ramp_s): a rate step at t = 0 makes the servo accelerate the bodies beyond the sensor, which it
# reads as ~4 N, above the contact threshold, in the air. K_f 4.5e-4: the arm's compliance in series with the plate.
name: contact_press_panda
description: Press a plate with 20 N then 40 N on the Franka Panda, kernel self-motion on joint 7
duration_s: 1.8
arm:
  model: package://example-robot-data/robots/panda_description/urdf/panda.urdf
  tool_frame: panda_hand_tcp
  q0_rad: [0.0, -0.7853981633974483, 0.0, -2.356194490192345, 0.0, 1.5707963267948966, 0.7853981633974483]
  sensor_between: [panda_link6, panda_link7]
plant:
  time_step: 0.001
  discrete_contact_approximation: sap
  contact_model: point
contact:
  bodies:
    - name: plate
      size_m: [0.1, 0.1, 0.01]
      xyz_m: [0.333890567, 0.0, 0.456882052]
      rpy_deg: [90.0, 0.0, -90.0]
      material:
        point_stiffness_N_per_m: 1.0e5
        relaxation_time_s: 0.01
        static_friction: 0.5
        dynamic_friction: 0.5
  tool_tip:
    radius_m: 0.005
    offset_m: [0.015, 0.0, 0.0]  # a probe 15 mm ahead of the fingertips (the hand clear of the plate)
kernel:
  independent_joints: [panda_joint7]
  rate_rad_per_s: [0.15]
  period_s: 0.01
  anchor: planned
task:
  approach_speed_m_per_s: 0.01
  contact_threshold_N: 1.0
  force_gain_m_per_s_per_N: 0.00045
  max_feed_m_per_s: 0.02
  start_ramp_s: 0.2
  phases:
    - {force_N: 20.0, ramp_s: 0.1, hold_s: 0.7}
    - {force_N: 40.0, ramp_s: 0.0, hold_s: 0.7}
