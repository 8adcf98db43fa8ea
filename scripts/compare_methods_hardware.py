"""The methods ranked ideal and on realistic hardware (`kernel-drake`'s `kernel_drake.apps.compare_methods_hardware`; `--help` says more)."""

import sys

from kernel_drake.apps.launch import launch

if __name__ == "__main__":
    sys.exit(launch("compare_methods_hardware"))
