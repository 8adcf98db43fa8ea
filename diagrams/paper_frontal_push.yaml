# Paper, section 5, first experiment: the three kernel trajectories of Fig. 4 tracked while the
# 7th link is pushed frontally. The paper's Fig. 7 (measured joints), Fig. 8 (measured and
# theoretical orientation error; deviation 0.0171 rad), Fig. 9 (measured tool position: 1-2 mm
# in X and Z, about 4 mm in Y from the theoretical), Fig. 10 (measured force, sensor frame).
# The push's magnitude and timing are not in the paper: ours are chosen (10 N, 0.5-2.6 s).
name: paper_frontal_push
description: Three kernel trajectories, frontal push on the 7th link (Figs. 7-10)
duration_s: 3.0
kernel:
  period_s: 1.0
  anchor: planned
pushes:
  - direction: frontal
    peak_N: 10.0
    start_s: 0.5
    rise_s: 0.3
    hold_s: 1.5
    fall_s: 0.3
