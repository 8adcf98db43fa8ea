# contact_breakthrough.yaml by parallel control (kernel_drake.systems.contact_control, in place of the servo; the
# same sensor, drives and model): the source approaches, then holds its set-point, the controller presses.
name: contact_breakthrough_parallel
description: Press a plate that gives way at 30 N; the task stops feeding when the force is lost (parallel force/position control)
duration_s: 1.7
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
kernel:
  period_s: 0.01
  anchor: planned
task:
  approach_speed_m_per_s: 0.01
  contact_threshold_N: 1.0
  force_gain_m_per_s_per_N: 0.0002  # K_f: K_f k T = 0.2 with the plate's 1e5 N/m and T = 10 ms
  max_feed_m_per_s: 0.02
  phases:
    - {force_N: 20.0, ramp_s: 0.1, hold_s: 0.5}
    - {force_N: 40.0, ramp_s: 0.5, hold_s: 0.3}
  method: parallel
  cartesian:
    stiffness_N_per_m: 20000.0
    rotational_stiffness_Nm_per_rad: 2000.0
    damping_ratio: 1.0
    null_space_stiffness_Nm_per_rad: 20.0
    force_proportional_gain: 0.5
    force_integral_gain_per_s: 20.0
