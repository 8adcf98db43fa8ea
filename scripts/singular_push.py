"""Run a scenario that heads for a singular configuration (default diagrams/singular_push.yaml) (`kernel-drake`'s `kernel_drake.apps.singular_push`; `--help` says more)."""

import sys

from kernel_drake.apps.singular_push import main

if __name__ == "__main__":
    sys.exit(main())
