"""Do online anchors make the redundant joints oscillate? (Drake issue 9773 saw it with closed-loop
differential IK.) Runs measured and projected anchors every N servo samples under a 9 s push
from the left and plots the tracking error of the redundant joints (`kernel_drake.experiments.online`);
writes online_stability.png and online_stability.json into --out (default out/online_stability/).
The runs are points on the study engine (Dask: a LocalCluster of --workers processes, default one
per core, or the running scheduler at --scheduler tcp://HOST:PORT) with its progress display; the
last line names the folder and what it holds.
"""

import argparse
import sys

from kernel_drake.apps.cli import ArgumentParser, positive_seconds, run_guarded
from kernel_drake.apps.run_study import add_cluster_arguments, check_cluster_arguments
from kernel_drake.experiments.online import MIN_DURATION_S, stability


def duration(text: str) -> float:
    """The argparse type of `--duration`: seconds, more than `MIN_DURATION_S` (the early window)."""
    value = positive_seconds(text)
    if not value > MIN_DURATION_S:
        raise argparse.ArgumentTypeError(f"must be more than {MIN_DURATION_S:g} s (the early window), got {text}")
    return value


def main(argv=None, prog: str = "online_stability") -> int:
    """The `kernel-drake online` command: parse `argv`, run, return the exit code."""
    parser = ArgumentParser(prog=prog, description=__doc__)
    parser.add_argument("--out", default="out/online_stability", help="output directory")
    parser.add_argument(
        "--duration", type=duration, default=10.0, help=f"duration of every run (s, more than {MIN_DURATION_S:g})"
    )
    add_cluster_arguments(parser)
    args = parser.parse_args(argv)
    check_cluster_arguments(parser, args)
    return run_guarded(prog, lambda: report(args))


def report(args) -> int:
    """Run the online-anchor stability comparison for `args.duration` s into `args.out`; returns 0."""
    stability(out_dir=args.out, duration_s=args.duration, workers=args.workers, scheduler=args.scheduler)
    return 0


if __name__ == "__main__":
    sys.exit(main())
