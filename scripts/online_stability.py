"""Do online anchors make the redundant joints oscillate? (Drake issue 9773 saw it with closed-loop (`kernel-drake`'s `kernel_drake.apps.online_stability`; `--help` says more)."""

import sys

from kernel_drake.launch import launch

if __name__ == "__main__":
    sys.exit(launch("online_stability"))
