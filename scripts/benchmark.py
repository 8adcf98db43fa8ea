"""Benchmark the full diagram against an all-C++ Drake diagram doing the same physical job, in one run (`kernel-drake`'s `kernel_drake.apps.benchmark`; `--help` says more)."""

import sys

from kernel_drake.launch import launch

if __name__ == "__main__":
    sys.exit(launch("benchmark"))
