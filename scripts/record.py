"""Record any scenario as a standalone 3-D HTML file (Drake's Meshcat, playable offline): the arm, the push as an arrow scaled by its force, the tool point's measured and theoretical paths and the reference pose (`kernel-drake`'s `kernel_drake.apps.record`; `--help` says more)."""

import sys

from kernel_drake.apps.launch import launch

if __name__ == "__main__":
    sys.exit(launch("record"))
