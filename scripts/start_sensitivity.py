"""How much do the paper's predicted numbers depend on the start configuration it does not give? (`kernel-drake`'s `kernel_drake.apps.start_sensitivity`; `--help` says more)."""

import sys

from kernel_drake.apps.launch import launch

if __name__ == "__main__":
    sys.exit(launch("start_sensitivity"))
