"""Reproduce the choice of the paper experiments' start configuration (the paper gives none).

Criterion, fixed before any of the paper's error figures were compared: among postures of the
default arm with q1 = 0, the tool in front of the base (x > 0.3 m) at a working height
(0.1 m < z < 0.4 m), and a kernel that shows the joint pairing the paper reports (q1 almost
still, q2 and q3 opposite, q4 with q6, q5 with q7, no joint faster than 1.5 × q7), take the one
whose 6×7 Jacobian [L; A] has the largest smallest singular value (seeded random search), and
round it to 0.05 rad (`kernel_drake.experiments.starts.choose_paper_start`).
"""

import sys

import numpy as np

from kernel_drake.apps.cli import ArgumentParser, add_search_arguments, run_guarded
from kernel_drake.apps.launch import lazy

starts = lazy("kernel_drake.experiments.starts")


def main(argv=None, prog: str = "choose_start") -> int:
    """The `kernel-drake choose-start` command: parse `argv`, run, return the exit code."""
    parser = add_search_arguments(ArgumentParser(prog=prog, description=__doc__), samples=3000, seed=2)
    args = parser.parse_args(argv)
    return run_guarded(prog, lambda: report(args))


def report(args) -> int:
    """Search the paper arm's start and print it (rad), the smallest singular value of [L; A] and the kernel
    direction; returns 0."""
    _, q, s = starts.choose_paper_start(samples=args.samples, seed=args.seed)
    print("start configuration (rad):", np.round(q, 3).tolist())
    print("smallest singular value of [L; A]:", round(s.sigma_min, 4))
    print("kernel direction (q7 at unit rate):", np.round(s.kernel_direction([6]).ravel(), 3).tolist())
    return 0


if __name__ == "__main__":
    sys.exit(main())
