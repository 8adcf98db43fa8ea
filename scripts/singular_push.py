"""Run a scenario that heads for a singular configuration (default diagrams/singular_push.yaml) (`kernel-drake`'s `kernel_drake.apps.singular_push`; `--help` says more)."""

import sys

from kernel_drake.launch import launch

if __name__ == "__main__":
    sys.exit(launch("singular_push"))
