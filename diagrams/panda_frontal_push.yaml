# A third-party arm with the paper's sensor feedforward: the Franka Emika Panda of the
# example-robot-data wheel (a test extra), named by its package, not by where pip put it. An F/T
# sensor weld is inserted before its last joint (`arm.sensor_between`: a 0.3 kg disc between
# panda_link6 and panda_link7, at panda_joint7's origin), so joint 7 lies beyond the sensor as on the
# paper's arm, and the servo feeds the measured push forward (servo.force_feedforward: sensor_frame).
# The kernel trajectory, on joint 7, is re-anchored every 0.1 s at the predicted midpoint of each
# segment and pulled back onto the reference pose (the Panda's kernel moves joint 1 about 1.7 times as
# fast as joint 7: the paper arm's one-second anchors would drift by centimetres). A frontal push of
# 10 N at the tool centre point, with the paper experiments' timing (0.5-2.6 s).
name: panda_frontal_push
description: Franka Panda (example-robot-data) with an F/T sensor before joint 7, kernel on joint 7, frontal push
duration_s: 3.0
arm:
  model: package://example-robot-data/robots/panda_description/urdf/panda.urdf
  tool_frame: panda_hand_tcp
  q0_rad: [0.0, -0.7853981633974483, 0.0, -2.356194490192345, 0.0, 1.5707963267948966, 0.7853981633974483]  # Franka's "ready" pose
  sensor_between: [panda_link6, panda_link7]
kernel:
  independent_joints: [panda_joint7]
  rate_rad_per_s: [0.25876]   # the paper arm's calibrated q7 rate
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
    point_m: [0.0, 0.0, 0.0]   # at the tool centre point (panda_hand_tcp)
