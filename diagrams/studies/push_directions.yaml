# From which directions can a push be held? 32 directions even on the sphere, the push of the
# paper's first experiment (0.5-2.6 s) turned to each, at 20 and 60 N. A run ends early ("stopped",
# orientation_tolerance) as soon as the tool has turned 0.1 rad from its start orientation (the
# kernel trajectories alone turn it 0.053 rad in 3 s).
name: push_directions
description: Pushes of 20 and 60 N from 32 directions even on the sphere, stopped beyond 0.1 rad
base: ../paper_frontal_push.yaml
mode: grid
set:
  - pushes[0].direction=vector
  - stop.max_orientation_error_rad=0.1
axes:
  - field: pushes[0].vector
    directions: {count: 32}
  - field: pushes[0].peak_N
    values: [20.0, 60.0]
metrics:
  - measured.orientation_error_rad.max
  - deviation.orientation_rad.max
  - measured.position_error_mm.max_norm
