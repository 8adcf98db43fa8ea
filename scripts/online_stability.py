"""Do online anchors make the redundant joints oscillate? Measured and projected anchors under a 9 s push from the left (`kernel-drake`'s `kernel_drake.apps.online_stability`; `--help` says more)."""

import sys

from kernel_drake.apps.launch import launch

if __name__ == "__main__":
    sys.exit(launch("online_stability"))
