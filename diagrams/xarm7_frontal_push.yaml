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
#   The servo does not feed that damping forward, so joint 7 (the softest servo joint, its gain
#   scaled by that inertia) lags by a few mrad.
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
