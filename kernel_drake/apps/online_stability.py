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

from kernel_drake.apps.cli import (
    ArgumentParser,
    add_cluster_arguments,
    add_json_argument,
    add_out_argument,
    add_set_argument,
    check_cluster_arguments,
    json_result,
    positive_seconds,
    run_guarded,
)
from kernel_drake.apps.launch import lazy
from kernel_drake.outputs import OutputDirectory

online = lazy("kernel_drake.experiments.online")


def duration(text: str) -> float:
    """The argparse type of `--duration`: seconds, more than `online.MIN_DURATION_S` (the early window)."""
    value = positive_seconds(text)
    if not value > online.MIN_DURATION_S:
        raise argparse.ArgumentTypeError(
            f"must be more than {online.MIN_DURATION_S:g} s (the early window), got {text}"
        )
    return value


def main(argv=None, prog: str = "online_stability") -> int:
    """The `kernel-drake online` command: parse `argv`, run, return the exit code."""
    parser = ArgumentParser(prog=prog, description=__doc__)
    add_out_argument(parser, "out/online_stability")
    parser.add_argument(
        "--duration", type=duration, default=10.0, help="duration of every run (s, longer than the early window)"
    )
    add_set_argument(parser, scope="in every run's scenario")
    add_json_argument(parser, what="online_stability.json's content; the progress goes to stderr")
    add_cluster_arguments(parser)
    args = parser.parse_args(argv)
    check_cluster_arguments(parser, args)
    return run_guarded(prog, lambda: report(args))


def report(args) -> int:
    """Run the online-anchor stability comparison for `args.duration` s into `args.out`; returns 0."""
    json_ = getattr(args, "json", False)
    OutputDirectory(args.out).check()  # a bad --out: said before the simulations
    json_result(json_, lambda: online.stability(out_dir=args.out, duration_s=args.duration,
                overrides=getattr(args, "set", []), workers=getattr(args, "workers", None),
                scheduler=getattr(args, "scheduler", None)))  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
