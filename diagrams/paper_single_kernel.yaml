# Paper, section 5: one kernel trajectory (system (3) solved once, at the start, never updated),
# no external force. The paper's Fig. 3 (desired kernel trajectories), Fig. 5 (theoretical
# orientation error, 0.1846 rad) and Fig. 6 (theoretical position error, [7.263, 4.43, 4.21] mm).
# The q7 rate (the scenario default) is calibrated on this run: kernel-drake calibrate.
name: paper_single_kernel
description: One kernel trajectory over 3 s, no push (Figs. 3, 5, 6)
duration_s: 3.0
kernel:
  period_s: 0.0          # never re-anchored
  anchor: planned
pushes: []
