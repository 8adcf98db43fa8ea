# Paper, section 5: a push on the 7th link from below while a kernel trajectory that is never
# updated is tracked (as the paper ran it). The paper's Fig. 11 (measured and theoretical
# orientation error, 0.087 rad), Fig. 12 (measured force) and Fig. 13 (measured joints);
# position errors up to 20 mm (Z) and 11 mm (Y). Push magnitude and timing: ours (10 N).
name: paper_push_below
description: One kernel trajectory (not re-anchored), push from below (Figs. 11-13)
duration_s: 3.0
kernel:
  period_s: 0.0
  anchor: planned
pushes:
  - direction: below
    peak_N: 10.0
    start_s: 0.5
    rise_s: 0.3
    hold_s: 1.5
    fall_s: 0.3
