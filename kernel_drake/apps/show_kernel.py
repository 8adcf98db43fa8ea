"""Print the sensibility of an arm at a configuration: A, L, the kernel of system (3) and the
four fibrations (paper, section 2 and eq. 3; `kernel_drake.experiments.kernel_at`)."""

import sys

from kernel_drake.apps.cli import ArgumentParser, run_guarded
from kernel_drake.apps.launch import lazy

kernel_at = lazy("kernel_drake.experiments.kernel_at")


def main(argv=None, prog: str = "show_kernel") -> int:
    """The `kernel-drake kernel` command: parse `argv`, run, return the exit code."""
    parser = ArgumentParser(prog=prog, description=__doc__)
    parser.add_argument("--model", help="URDF/SDFormat of the arm (default: the paper's 7-DOF arm)")
    parser.add_argument("--q", type=float, nargs="+", help="configuration, rad (default: the paper's start)")
    parser.add_argument("--independent", nargs="+", help="independent joint names (default: the last n - 6 joints)")
    args = parser.parse_args(argv)
    return run_guarded(prog, lambda: report(args))


def report(args) -> int:
    """Print A, L, the fibrations and the kernel direction of the arm at `args.q` (rad); returns 0."""
    print(kernel_at.describe_sensibility(model=args.model, q=args.q, independent=args.independent))
    return 0


if __name__ == "__main__":
    sys.exit(main())
