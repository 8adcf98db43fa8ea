"""Drilling through bone-like layers with the tool's axis held (`kernel-drake`'s `kernel_drake.apps.drill`; `--help` says more)."""

import sys

from kernel_drake.apps.launch import launch

if __name__ == "__main__":
    sys.exit(launch("drill"))
