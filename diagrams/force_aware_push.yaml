# Ours, beyond the paper: a frontal push beyond what the start posture can hold, held by the
# force-aware kernel law (kernel_drake/force_aware.py, docs/method.md "The force-aware kernel law").
# The start's static limit along the push (effort limits of models/vs6354b_7dof.urdf, servo
# feeding the measured wrench forward on every joint) is 82.9 N; the push ramps slowly to 1.5 ×
# that. Holding still (kernel.rate_rad_per_s: [0]) or the linear law saturates joint torques and
# the tool deviates; the force-aware law self-moves (q7 −0.95 → 0.08 rad) to a posture whose
# static limit is ~159 N. Compare them: kernel-drake force-aware.
# The start: a seeded static search over postures with the tool in front of the base (x > 0.3 m,
# 0.1 m < z < 0.5 m), for the largest gain of the force-aware law's static ascent (README,
# "The force-aware kernel law").
name: force_aware_push
description: Frontal push ramped to 1.5 × the start posture's static limit, held by the force-aware law
duration_s: 7.0
arm:
  q0_rad: [0.63, 0.37, -0.09, -1.77, -0.31, -2.2, -0.95]
kernel:
  law: force_aware
  rate_rad_per_s: [0.5]      # the force-aware law's cap on |q̇7|
  period_s: 0.05             # re-anchor (and re-read the wrench) every 50 ms
  anchor: planned
  manifold_iterations: 1     # each anchor pulled back onto the reference tool pose (no drift)
servo:
  force_feedforward: last_link   # the measured wrench fed forward on all 7 joints
pushes:
  - direction: frontal
    peak_N: 124.3            # 1.5 × 82.9 N
    start_s: 0.5
    rise_s: 5.0
    hold_s: 1.5
    fall_s: 0.0
