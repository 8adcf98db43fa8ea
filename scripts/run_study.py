"""Run a study (a sweep of scenarios) on Dask: a LocalCluster, or a running cluster with --scheduler (`kernel-drake`'s `kernel_drake.apps.run_study`; `--help` says more)."""

import sys

from kernel_drake.apps.launch import launch

if __name__ == "__main__":
    sys.exit(launch("run_study"))
