# A second third-party 7-joint arm with the paper's sensor feedforward: the UFACTORY xArm 7 of the
# example-robot-data wheel, named by its package. An F/T sensor weld is inserted before its last
# joint (`arm.sensor_between`: a 0.3 kg disc between link6 and link7, at joint7's origin).
# * The start: joint 2 tilted 0.6 rad, so that joints 1 and 3 are far from collinear (with the upper
#   arm upright they nearly are, and the per-joint servo, whose gains use only the diagonal of the
#   mass matrix, makes them fight each other into their effort limits), the flange in front of the
#   base at 0.33 m height. The kernel parameter is joint 1 (joint 3 counter-rotates, joints 5 and 6
#   follow, joint 7 barely moves).
# * The URDF's joint damping (2 N·m·s on joint 7, whose link has 1.4e-4 kg·m² about its axis, and
#   no rotor inertia: a 70 µs time constant) is stiff for the default 1 ms RK2 step: 0.1 ms here.
# * That damping (10, 10, 5, 5, 5, 2, 2 N·m·s on joints 1-7) against the servo's stiffness Ī·K1, with
#   Ī the links' inertia alone (Drake ignores the URDF's mechanicalReduction: no reflected rotor
#   inertia), lags every joint the self-motion moves by B·q̇_d/(Ī·K1): without feedforward the tool's
#   orientation drifts steadily to 9.6 mrad over the 3 s, with or without the push (0.49 mrad with
#   the damping set to 0). The servo feeds its model's damping forward (servo.damping_feedforward,
#   B·q̇_d): 0.44 mrad, the paper arm's order.
# A frontal push of 10 N, 0.1 m in front of the flange, with the paper experiments' timing.
name: xarm7_frontal_push
description: UFACTORY xArm 7 (example-robot-data) with an F/T sensor before joint 7, kernel on joint 1, frontal push
duration_s: 3.0
arm:
  model: package://example-robot-data/robots/xarm_description/urdf/xarm7.urdf
  tool_frame: link_eef
  q0_rad: [0.0, 0.6, 0.0, 1.0, -1.57, -1.2, 0.5]
  sensor_between: [link6, link7]
kernel:
  independent_joints: [joint1]
  rate_rad_per_s: [0.1]
  period_s: 0.1
  integration: midpoint
  manifold_iterations: 1
  anchor: planned
servo:
  force_feedforward: sensor_frame
  damping_feedforward: true   # the URDF's joint damping, at the desired rates
pushes:
  - direction: frontal
    peak_N: 10.0
    start_s: 0.5
    rise_s: 0.3
    hold_s: 1.5
    fall_s: 0.3
    point_m: [0.0, 0.0, 0.1]   # on the flange axis, 0.1 m out (link_eef is the flange)
simulator:
  max_step_size: 0.0001
