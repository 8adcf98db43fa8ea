"""How much do the paper's predicted numbers depend on the start configuration it does not give?

For seeded random postures of the kind `kernel-drake choose-start` chooses from (tool in front at
working height, the kernel pairing the paper reports), calibrate the q7 rate so that one kernel
trajectory drifts 0.1846 rad in 3 s (as for our start), then compute, kinematically (the
theoretical trajectories of `KernelTrajectorySource`, planned anchors), the single trajectory's
position error and the three-trajectory orientation error. Prints their spread (5th-95th
percentiles) beside the paper's numbers and ours (`kernel_drake.experiments.starts.start_sensitivity`).

The postures are the points of the study diagrams/studies/start_sensitivity.yaml, run on Dask
(`kernel-drake study`): a LocalCluster of --workers processes (default one per core), or the
running cluster at --scheduler tcp://HOST:PORT. Each posture's result is kept in --out (default
out/studies/start_sensitivity/), so a rerun, or one with more --samples, computes only new ones.
"""

import sys

from kernel_drake.apps.cli import (
    ArgumentParser,
    add_cluster_arguments,
    add_json_argument,
    add_out_argument,
    add_search_arguments,
    check_cluster_arguments,
    json_result,
    run_guarded,
)
from kernel_drake.apps.launch import lazy

starts = lazy("kernel_drake.experiments.starts")


def main(argv=None, prog: str = "start_sensitivity") -> int:
    """The `kernel-drake start-sensitivity` command: parse `argv`, run, return the exit code."""
    parser = add_search_arguments(
        ArgumentParser(prog=prog, description=__doc__),
        samples=200,
        seed=5,
        samples_help="start configurations to calibrate",
    )
    add_out_argument(parser, None, shown="out/studies/start_sensitivity")
    add_cluster_arguments(parser)
    add_json_argument(parser, what="the spread of the predicted numbers and each start's")
    args = parser.parse_args(argv)
    check_cluster_arguments(parser, args)
    return run_guarded(prog, lambda: report(args))


def report(args) -> int:
    """Run the start-sensitivity study (each start with its own calibrated q7 rate) and print its table; returns 0."""
    json_ = getattr(args, "json", False)
    result = json_result(json_, lambda: starts.start_sensitivity(
        samples=args.samples, seed=args.seed, out_dir=args.out, workers=args.workers, scheduler=args.scheduler))  # fmt: skip
    if json_:
        return 0
    print(f"{result['samples']} start configurations, each with its own calibrated q7 rate")
    print(starts.sensitivity_table(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
