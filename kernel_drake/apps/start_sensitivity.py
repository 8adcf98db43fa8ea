"""How much do the paper's predicted numbers depend on the start configuration it does not give?

For seeded random postures of the kind `scripts/choose_start.py` chooses from (tool in front at
working height, the kernel pairing the paper reports), calibrate the q7 rate so that one kernel
trajectory drifts 0.1846 rad in 3 s (as for our start), then compute, kinematically (the
theoretical trajectories of `KernelTrajectorySource`, planned anchors), the single trajectory's
position error and the three-trajectory orientation error. Prints their spread (5th-95th
percentiles) beside the paper's numbers and ours (`kernel_drake.starts.start_sensitivity`).
"""

import sys

from kernel_drake import starts
from kernel_drake.cli import ArgumentParser, run_guarded


def main(argv=None, prog: str = "start_sensitivity") -> int:
    parser = starts.add_search_arguments(
        ArgumentParser(prog=prog, description=__doc__),
        samples=200,
        seed=5,
        samples_help="start configurations to calibrate",
    )
    args = parser.parse_args(argv)
    return run_guarded(prog, lambda: report(args))


def report(args) -> int:
    result = starts.start_sensitivity(samples=args.samples, seed=args.seed)
    print(f"{result['samples']} start configurations, each with its own calibrated q7 rate")
    print(starts.sensitivity_table(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
