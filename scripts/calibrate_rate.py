"""Calibrate the one number the paper does not give: the q7 rate of the kernel law (`kernel-drake`'s `kernel_drake.apps.calibrate_rate`; `--help` says more)."""

import sys

from kernel_drake.apps.launch import launch

if __name__ == "__main__":
    sys.exit(launch("calibrate_rate"))
