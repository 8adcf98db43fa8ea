"""Compare the paper's method, our online kernel trajectories and the conventional methods in
the same diagram and servo, under no push and the paper's three pushes (`kernel_drake.experiments.methods`).

Writes compare.md and compare.json (max measured and theoretical orientation error, max
position error, peak torque and saturation, self-motion achieved, cost per control step of
the trajectory generation; the goals, and the comparison with the pseudo-inverse baseline) and
orientation_<push>.png into --out (default out/compare/). The runs are points on the study engine
(Dask: a LocalCluster of --workers processes, default one per core, or the running scheduler at
--scheduler tcp://HOST:PORT), with its progress display; the cost per control step is measured
here, one method after another. The last line names the folder and what it holds.
"""

import sys

from kernel_drake.apps.cli import ArgumentParser, positive_seconds, run_guarded
from kernel_drake.apps.run_study import add_cluster_arguments, check_cluster_arguments
from kernel_drake.experiments.methods import METHODS, compare


def main(argv=None, prog: str = "compare_methods") -> int:
    """The `kernel-drake compare` command: parse `argv`, run, return the exit code."""
    parser = ArgumentParser(prog=prog, description=__doc__)
    parser.add_argument("--out", default="out/compare", help="output directory (default: out/compare)")
    parser.add_argument("--duration", type=positive_seconds, default=3.0, help="duration of every run (s)")
    parser.add_argument("--methods", nargs="+", choices=sorted(METHODS), help="a subset of the methods")
    add_cluster_arguments(parser)
    args = parser.parse_args(argv)
    check_cluster_arguments(parser, args)
    return run_guarded(prog, lambda: report(args))


def report(args) -> int:
    """Compare the methods (all, or `args.methods`) under the pushes for `args.duration` s into `args.out`."""
    compare(out_dir=args.out, duration_s=args.duration, methods=args.methods, workers=args.workers,
            scheduler=args.scheduler)  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
