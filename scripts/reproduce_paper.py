"""Reproduce the paper's section 5: every experiment, its figures, its numbers beside ours, and a 3-D recording of each, into --out (default out/paper/) (`kernel-drake`'s `kernel_drake.apps.reproduce_paper`; `--help` says more)."""

import sys

from kernel_drake.apps.launch import launch

if __name__ == "__main__":
    sys.exit(launch("reproduce_paper"))
