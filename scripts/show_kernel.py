"""Print the sensibility of an arm at a configuration: A, L, the kernel of system (3) and the four fibrations (paper, section 2 and eq. 3) (`kernel-drake`'s `kernel_drake.apps.show_kernel`; `--help` says more)."""

import sys

from kernel_drake.apps.launch import launch

if __name__ == "__main__":
    sys.exit(launch("show_kernel"))
