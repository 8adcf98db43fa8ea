"""Calibrate the one number the paper does not give: the q7 rate of the kernel law.

The rate is chosen so that the single kernel trajectory's theoretical orientation error at 3 s
(the paper's Fig. 5, one kernel trajectory) equals the paper's 0.1846 rad. Every other figure
of the reproduction is a prediction. Prints the rate to put in
`kernel_drake.scenario.CALIBRATED_Q7_RATE_RAD_PER_S`.
"""

import argparse
import copy
from pathlib import Path

from scipy.optimize import brentq

from kernel_drake.diagram import build_diagram
from kernel_drake.scenario import load_scenario

PAPER_SINGLE_KERNEL_ERROR_RAD = 0.1846
SCENARIO = Path(__file__).resolve().parent.parent / "diagrams" / "paper_single_kernel.yaml"


def theoretical_error_rad(scenario, rate: float) -> float:
    """Theoretical orientation error at the end of a never re-anchored kernel trajectory.

    Without re-anchoring events the source's q_d(t) is a closed form, so evaluating the diagram's
    theoretical monitor at t = duration gives what the simulation logs there.
    """
    scenario = copy.deepcopy(scenario)
    scenario.kernel.rate_rad_per_s = [rate]
    diagram, handles = build_diagram(scenario)
    context = diagram.CreateDefaultContext()
    context.SetTime(scenario.duration_s)
    monitor = handles.monitors["theoretical"]
    return float(monitor.GetOutputPort("orientation_error").Eval(monitor.GetMyContextFromRoot(context))[0])


def run(*, target_rad: float = PAPER_SINGLE_KERNEL_ERROR_RAD) -> float:
    scenario = load_scenario(SCENARIO)
    assert scenario.kernel.period_s == 0, "calibrate on the never re-anchored trajectory"
    return brentq(lambda w: theoretical_error_rad(scenario, w) - target_rad, 0.05, 0.5, xtol=1e-7)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--target-rad", type=float, default=PAPER_SINGLE_KERNEL_ERROR_RAD)
    args = parser.parse_args(argv)
    rate = run(target_rad=args.target_rad)
    print(f"q7 rate: {rate:.6f} rad/s (theoretical orientation error at 3 s: {args.target_rad} rad)")


if __name__ == "__main__":
    main()
