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
from kernel_drake.experiments.method_table import METHODS
from kernel_drake.outputs import OutputDirectory
from kernel_drake.sim.scenario import loads_scenario

methods = lazy("kernel_drake.experiments.methods")


def main(argv=None, prog: str = "compare_methods") -> int:
    """The `kernel-drake compare` command: parse `argv`, run, return the exit code."""
    parser = ArgumentParser(prog=prog, description=__doc__)
    add_out_argument(parser, "out/compare")
    parser.add_argument("--duration", type=positive_seconds, default=3.0, help="duration of every run (s)")
    parser.add_argument("--methods", nargs="+", choices=sorted(METHODS), help="a subset of the methods")
    add_set_argument(parser, scope="in every method's scenario (before the push)")
    add_json_argument(parser, what="compare.json's content; the progress goes to stderr")
    add_cluster_arguments(parser)
    args = parser.parse_args(argv)
    check_cluster_arguments(parser, args)
    return run_guarded(prog, lambda: report(args))


def report(args) -> int:
    """Compare the methods (all, or `args.methods`) under the pushes for `args.duration` s into `args.out`."""
    json_, overrides = getattr(args, "json", False), getattr(args, "set", [])
    for method in args.methods or METHODS:  # a bad --set: said before the simulations load
        loads_scenario(METHODS[method].yaml, source=f"compare_methods:{method}", overrides=overrides)
    OutputDirectory(args.out).check()
    json_result(json_, lambda: methods.compare(out_dir=args.out, duration_s=args.duration, methods=args.methods,
                overrides=overrides, workers=getattr(args, "workers", None), scheduler=getattr(args, "scheduler", None)))  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
