"""Reproduce the choice of the start configuration of the 8-joint arm (models/arm8_8dof.urdf).

Criterion (fixed before any scenario was run): among postures with q1 = 0, the tool in front of
the base (x > 0.35 m) at a working height (0.1 m < z < 0.4 m), the elbow bent (q4 in 0.1–1.2 rad)
and the wrist pitched (|q6| in 0.4–1.2 rad), take the one that maximizes the smaller of

* the smallest singular value of the 6×8 Jacobian [L; A] (distance from a singular posture), and
* the smallest singular value of its 6×6 dependent block (the columns of the joints other than
  the independent joints 3 and 8: how well the kernel direction D is conditioned),

subject to: no entry of D above 2 (no joint faster than twice the independent joints: at the
calibrated 0.259 rad/s every joint stays far below its velocity limit), and, along the straight
3 s kernel line q0 + t·D·ω (the single-kernel scenario: ω = 0.259 rad/s on joint 3 and
±0.259 rad/s on joint 8, the sense searched too), a Jacobian smallest singular value ≥ 0.1,
every joint at least 0.3 rad inside its limits and a tool orientation error (the first-order
drift of a kernel trajectory) of at most 0.1 rad. Seeded random search; rounded to 0.05 rad and
re-checked (`kernel_drake.experiments.starts.choose_arm8_start`).
"""

import sys

import numpy as np

from kernel_drake.apps.cli import ArgumentParser, add_search_arguments, run_guarded
from kernel_drake.apps.launch import lazy

starts = lazy("kernel_drake.experiments.starts")


def main(argv=None, prog: str = "choose_start_arm8") -> int:
    """The `kernel-drake choose-start-arm8` command: parse `argv`, run, return the exit code."""
    parser = add_search_arguments(ArgumentParser(prog=prog, description=__doc__), samples=8000, seed=0)
    args = parser.parse_args(argv)
    return run_guarded(prog, lambda: report(args))


def report(args) -> int:
    """Search the 8-joint arm's start and print it (rad), its rates (rad/s), the tool position in W (m), the singular
    values, the kernel directions and the drift (rad); returns 0."""
    arm, q, omega, start = starts.choose_arm8_start(samples=args.samples, seed=args.seed)
    joints = ", ".join(starts.ARM8_INDEPENDENT)
    print("start configuration (rad):", np.round(q, 3).tolist())
    print(f"rates of {joints} (rad/s):", np.round(omega, 5).tolist())
    print("tool position in W (m):", np.round(arm.tool_pose(q).translation(), 4).tolist())
    print("smallest singular value of [L; A]:", round(start.sigma_min, 4))
    print("smallest singular value of the dependent 6x6 block:", round(start.sigma_dependent, 4))
    print(f"kernel directions (joints {joints} at unit rate), as columns:")
    print(np.round(start.D, 3))
    print("fastest joint at these rates (rad/s):", round(start.max_rate_rad_per_s, 4))
    print("largest tool orientation error along the 3 s kernel line (rad):", round(start.drift_rad, 4))
    return 0


if __name__ == "__main__":
    sys.exit(main())
