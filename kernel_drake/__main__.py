"""`python -m kernel_drake COMMAND ...`: the `kernel-drake` command."""

import sys

from kernel_drake.apps import main

if __name__ == "__main__":
    sys.exit(main())
