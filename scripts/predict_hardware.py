"""Predict the paper's push deviations on realistic hardware: for each of the three push experiments, --draws seeded draws of `hardware: {profile: realistic}` (models/README.md: the magnitudes and their sources) → median and 5-95 % band of every number the paper reports for it, and a one-at-a-time ablation (each imperfection alone, --ablation-draws seeds, at 1×, 3× and 10× its profile magnitude) (`kernel-drake`'s `kernel_drake.apps.predict_hardware`; `--help` says more)."""

import sys

from kernel_drake.apps.launch import launch

if __name__ == "__main__":
    sys.exit(launch("predict_hardware"))
