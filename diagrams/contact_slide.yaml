# Slide: the press's plate (200 x 200 mm) pressed with 15 N (a 0.1 s ramp after contact) while the
# tool point slides 50 mm along it at 10 mm/s, from 0.4 s after contact, along W's y axis projected on
# the surface. The held tool pose's reference moves along the surface tangent in SF_p0 as the feed
# moves it along the normal (kernel_drake.systems.force_task), the speed ramped up and down over 0.2 s;
# friction mu = 0.5 drags on the tip (7.5 N), fed forward by the servo on all 7 joints; the paper's
# kernel self-motion runs (slower, for the 6 s run). Goals: normal-force RMS error <= 5 % over the slide, tangential
# path error <= 0.5 mm.
name: contact_slide
description: Press a plate with 15 N while sliding 50 mm along it at 10 mm/s
duration_s: 6.4
plant:
  time_step: 0.001
  discrete_contact_approximation: sap
  contact_model: point
contact:
  bodies:
    - name: plate
      size_m: [0.2, 0.2, 0.01]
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
servo:
  force_feedforward: last_link  # the friction drag fed forward on all 7 joints (joint 7 too)
kernel:
  period_s: 0.01
  anchor: planned
  rate_rad_per_s: [0.1]  # q7's self-motion slower than the paper's 0.259 rad/s: at that rate joint 5 reaches its limit margin after ~3.7 s
task:
  approach_speed_m_per_s: 0.01
  contact_threshold_N: 1.0
  force_gain_m_per_s_per_N: 0.0002  # K_f: K_f k T = 0.2 with the plate's 1e5 N/m and T = 10 ms
  max_feed_m_per_s: 0.02
  phases:
    - {force_N: 15.0, ramp_s: 0.1, hold_s: 5.9}
  slide: {direction_W: [0.0, 1.0, 0.0], distance_m: 0.05, speed_m_per_s: 0.01, start_s: 0.4, ramp_s: 0.2}
