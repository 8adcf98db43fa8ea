# Beyond the paper: "if some higher magnitude force is applied to the end-effector, and physically
# the robot is not capable to maintain it, then it will be driven to a singular configuration by
# the Kernel trajectories." From a start near the wrist singularity (q5 small: joints 4 and 6
# nearly coaxial) the kernel trajectory moves q5 towards 0, and a 100 N frontal push asks
# joints 3 and 7 for more than their 25 and 5 N·m: they saturate, the arm gives way, and the
# online (measured) anchors follow it towards the singular configuration. The source holds the
# self-motion before the kernel cannot be solved (sigma_min below kernel.min_singular_value, a
# change of the kernel dimension, or a joint rate over its limit), and the summary says when and
# why. kernel-drake singular plots it. With 60 N (or from the left) the source holds at the
# joint velocity limits instead, as the wrist rates grow like 1/q5.
name: singular_push
description: Kernel trajectory into the wrist singularity under a push the arm cannot hold
duration_s: 3.0
arm:
  q0_rad: [0.0, 0.35, 0.7, 0.05, 0.3, 0.05, 0.3]
# The push is one the arm cannot hold, on purpose: the run goes on while the arm is flung
# (faster than its velocity limits, a little past a joint's range) to show where the source holds.
stop:
  velocity_limit_factor: 3.0
  joint_range_margin_rad: 0.1
kernel:
  period_s: 0.003
  anchor: measured
  min_singular_value: 0.06
pushes:
  - direction: frontal
    peak_N: 100.0
    start_s: 0.3
    rise_s: 0.3
    hold_s: 2.0
    fall_s: 0.3
