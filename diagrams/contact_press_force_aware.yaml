# contact_press.yaml with the force-aware kernel law (kernel.law: force_aware): the kernel self-motion
# redistributes the joint torques for the sensed contact force (kernel_drake.systems.force_task).
# Contact task: the tool's tip (a 5 mm sphere at the tool point) approaches a compliant plate along the
# tool's x axis at 10 mm/s, senses contact (1 N), then presses it with 20 N (a 0.1 s ramp, a 0.7 s
# hold) and a step to 40 N (0.7 s hold), the paper's kernel self-motion running (planned anchors every
# 10 ms). The force loop commands the normal position in SF_p0, the drill's feed
# (kernel_drake.systems.force_task). Drake's discrete plant with SAP and point contact (docs/contact.md).
# The plate: 100 x 100 x 10 mm, its face 2 mm ahead of the tip at the paper's start, across the tool's
# x axis (a_W = [0.98505, -0.14882, -0.08682]): centre = tool point + 12 mm a_W, its z axis -a_W.
name: contact_press_force_aware
description: Press a plate with 20 N then 40 N, kernel self-motion running, force loop in SF_p0 (the force-aware kernel law)
duration_s: 1.8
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
  tool_tip:
    radius_m: 0.005
    offset_m: [0.0, 0.0, 0.0]
kernel:
  period_s: 0.01
  anchor: planned
  law: force_aware
task:
  approach_speed_m_per_s: 0.01
  contact_threshold_N: 1.0
  force_gain_m_per_s_per_N: 0.0002  # K_f: K_f k T = 0.2 with the plate's 1e5 N/m and T = 10 ms
  max_feed_m_per_s: 0.02
  phases:
    - {force_N: 20.0, ramp_s: 0.1, hold_s: 0.7}
    - {force_N: 40.0, ramp_s: 0.0, hold_s: 0.7}
