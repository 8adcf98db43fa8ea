"""Which pushes can the arm hold? The static and the simulated force envelope, per method and arm (`kernel-drake force-envelope`; `kernel_drake.apps.force_envelope`, `--help` says more)."""

import sys

from kernel_drake.apps.launch import launch

if __name__ == "__main__":
    sys.exit(launch("force_envelope"))
