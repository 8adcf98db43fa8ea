# The press (contact_press.yaml) on Drake's hydroelastic contact: the plate and the tip sphere compliant-
# hydroelastic (E = 1e7 Pa each; AddCompliantHydroelasticProperties), the discrete plant with SAP at 1 ms,
# contact_model hydroelastic_with_fallback. The contact is softer than the point contact's 1e5 N/m at 20 N,
# so the explicit force law's gain is 5x the press's. docs/contact.md.
name: contact_press_hydroelastic
description: Press a plate with 20 N then 40 N on hydroelastic contact (a compliant plate and tip), kernel self-motion running
duration_s: 1.8
plant:
  time_step: 0.001
  discrete_contact_approximation: sap
  contact_model: hydroelastic_with_fallback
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
        hydroelastic_modulus_Pa: 1.0e7   # compliant-hydroelastic
        resolution_hint_m: 0.005
  tool_tip:
    radius_m: 0.005
    offset_m: [0.0, 0.0, 0.0]
    material:
      point_stiffness_N_per_m: 1.0e8
      hydroelastic_modulus_Pa: 1.0e7
      resolution_hint_m: 0.0005     # R/10: within 2 % of the closed form (tests/systems/test_contact_hydroelastic.py)
kernel:
  period_s: 0.01
  anchor: planned
task:
  approach_speed_m_per_s: 0.01
  contact_threshold_N: 1.0
  force_gain_m_per_s_per_N: 0.001  # K_f: 5x the point-contact press's, for the softer hydroelastic contact
  max_feed_m_per_s: 0.02
  phases:
    - {force_N: 20.0, ramp_s: 0.1, hold_s: 0.7}
    - {force_N: 40.0, ramp_s: 0.0, hold_s: 0.7}
