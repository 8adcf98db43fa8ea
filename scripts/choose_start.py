"""Reproduce the choice of the paper experiments' start configuration (the paper gives none) (`kernel-drake`'s `kernel_drake.apps.choose_start`; `--help` says more)."""

import sys

from kernel_drake.apps.launch import launch

if __name__ == "__main__":
    sys.exit(launch("choose_start"))
