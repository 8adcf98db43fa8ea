"""Compare the paper's method, our online kernel trajectories and the conventional methods in the same diagram and servo, under no push and the paper's three pushes (`kernel_drake.experiments.methods`) (`kernel-drake`'s `kernel_drake.apps.compare_methods`; `--help` says more)."""

import sys

from kernel_drake.apps.launch import launch

if __name__ == "__main__":
    sys.exit(launch("compare_methods"))
