"""Run one scenario file: write its logs (logs.npz) and summary.json into --out, print the summary (`kernel-drake`'s `kernel_drake.apps.run_scenario`; `--help` says more)."""

import sys

from kernel_drake.apps.launch import launch

if __name__ == "__main__":
    sys.exit(launch("run_scenario"))
