"""Calibrate the one number the paper does not give: the q7 rate of the kernel law.

The rate is chosen so that the single kernel trajectory's theoretical orientation error at 3 s
(the paper's Fig. 5, one kernel trajectory) equals the paper's 0.1846 rad
(`kernel_drake.experiments.calibration`). Every other figure of the reproduction is a prediction. Prints the
rate to put in `kernel_drake.sim.scenario.CALIBRATED_Q7_RATE_RAD_PER_S`.
"""

import sys

from kernel_drake.apps.cli import ArgumentParser, run_guarded
from kernel_drake.apps.launch import lazy

calibration = lazy("kernel_drake.experiments.calibration")


def main(argv=None, prog: str = "calibrate_rate") -> int:
    """The `kernel-drake calibrate` command: parse `argv`, run, return the exit code."""
    parser = ArgumentParser(prog=prog, description=__doc__)
    parser.add_argument(
        "--target-rad",
        type=float,
        help="theoretical orientation error at 3 s to match (default: the paper's, Fig. 5)",
    )
    args = parser.parse_args(argv)
    return run_guarded(prog, lambda: report(args))


def report(args) -> int:
    """Calibrate the q7 rate (rad/s) to `args.target_rad` and print it; returns 0."""
    target_rad = calibration.CALIBRATION_TARGET_RAD if args.target_rad is None else args.target_rad
    rate = calibration.calibrate_q7_rate(target_rad=target_rad)
    print(f"q7 rate: {rate:.6f} rad/s (theoretical orientation error at 3 s: {target_rad} rad)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
