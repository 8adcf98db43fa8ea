# How much do the paper's predicted numbers depend on the start configuration it does not give?
# Seeded paper-style postures (kernel_drake.kinematics.postures.is_paper_style), each with its own
# kinematically calibrated q7 rate: the single trajectory's position error and the three
# trajectories' orientation error (kernel_drake.experiments.starts.planned_summary). kernel-drake start-sensitivity
# runs this study and takes the percentiles over the first 200 postures that can be calibrated.
name: start_sensitivity
description: The paper's predicted errors from 200 seeded paper-style start postures
base: ../paper_single_kernel.yaml
evaluate: planned_errors
mode: zip
axes:
  - field: arm.q0_rad
    postures: {kind: paper_style, count: 200, seed: 5}
