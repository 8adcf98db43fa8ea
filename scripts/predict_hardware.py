"""Predict the paper's push deviations on realistic hardware (`kernel-drake`'s `kernel_drake.apps.predict_hardware`; `--help` says more)."""

import sys

from kernel_drake.launch import launch

if __name__ == "__main__":
    sys.exit(launch("predict_hardware"))
