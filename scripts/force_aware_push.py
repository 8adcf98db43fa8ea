"""Holding still, the linear law and the force-aware law under a push beyond the start posture's static limit (`kernel-drake`'s `kernel_drake.apps.force_aware_push`; `--help` says more)."""

import sys

from kernel_drake.apps.launch import launch

if __name__ == "__main__":
    sys.exit(launch("force_aware_push"))
