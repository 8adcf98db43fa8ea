# Paper, section 5: the three kernel trajectories of Fig. 4 tracked while the 7th link is
# pushed from the left. The paper's Fig. 14 (measured and theoretical orientation error,
# 0.0045 rad, close to the theoretical) and Fig. 15 (measured force). Push: ours (10 N).
name: paper_push_left
description: Three kernel trajectories, push from the left (Figs. 14, 15)
duration_s: 3.0
kernel:
  period_s: 1.0
  anchor: planned
pushes:
  - direction: left
    peak_N: 10.0
    start_s: 0.5
    rise_s: 0.3
    hold_s: 1.5
    fall_s: 0.3
