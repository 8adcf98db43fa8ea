# The slide (contact_slide.yaml) on the Franka Panda (example-robot-data, the `arms` extra; its sensor
# weld before joint 7, its "ready" start as in panda_frontal_push.yaml): the plate of
# contact_press_panda.yaml (its probe tip), 200 x 200 mm, its centre 70 mm below the tool point, pressed with 15 N while the tool point slides 50 mm along W's
# y axis at 10 mm/s from 0.4 s after contact; friction mu = 0.5 fed forward by the servo from the sensor
# (servo.force_feedforward: sensor_frame, the default; last_link drives joint 7 past its velocity limit at contact);
# the kernel self-motion on joint 7 at 0.1 rad/s; the approach and the self-motion start from rest
# over 0.2 s (task.start_ramp_s: a rate step at t = 0 reads as ~4 N of inertia beyond the sensor).
name: contact_slide_panda
description: Press a plate with 15 N while sliding 50 mm along it at 10 mm/s on the Franka Panda
duration_s: 6.4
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
      size_m: [0.2, 0.2, 0.01]
      xyz_m: [0.333890567, 0.0, 0.416882052]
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
  rate_rad_per_s: [0.1]
  period_s: 0.01
  anchor: planned
task:
  approach_speed_m_per_s: 0.01
  contact_threshold_N: 1.0
  force_gain_m_per_s_per_N: 0.0004  # K_f: the arm's compliance in series with the plate's 1e5 N/m
  max_feed_m_per_s: 0.02
  start_ramp_s: 0.2
  phases:
    - {force_N: 15.0, ramp_s: 0.1, hold_s: 5.9}
  slide: {direction_W: [0.0, 1.0, 0.0], distance_m: 0.05, speed_m_per_s: 0.01, start_s: 0.4, ramp_s: 0.2}
