# Paper, section 5: system (3) updated every 1 s with the current (theoretical) joint values:
# three connected kernel trajectories over 3 s, no external force. The paper's Fig. 4
# (desired kernel trajectories) and Fig. 5 (theoretical orientation error, 0.0454 rad).
name: paper_three_kernels
description: Three kernel trajectories (re-anchored every 1 s), no push (Figs. 4, 5)
duration_s: 3.0
kernel:
  period_s: 1.0
  anchor: planned
pushes: []
