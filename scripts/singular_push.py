"""Run a scenario that heads for a singular configuration (default diagrams/singular_push.yaml) and plot what happens: the Jacobian's smallest singular value and the kernel dimension at each anchor, the joints, the desired joint rates against their limits, torque saturation, the push and the orientation error (`kernel-drake`'s `kernel_drake.apps.singular_push`; `--help` says more)."""

import sys

from kernel_drake.apps.launch import launch

if __name__ == "__main__":
    sys.exit(launch("singular_push"))
