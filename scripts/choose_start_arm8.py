"""Reproduce the choice of the start configuration of the 8-joint arm (models/arm8_8dof.urdf) (`kernel-drake`'s `kernel_drake.apps.choose_start_arm8`; `--help` says more)."""

import sys

from kernel_drake.apps.launch import launch

if __name__ == "__main__":
    sys.exit(launch("choose_start_arm8"))
