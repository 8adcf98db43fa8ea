"""Where to stand for a known force: the posture of the scenario's start self-motion (the same tool
pose) whose static limit along the force is the largest (`kernel_drake.kinematics.reach`), its
limit against the start posture's, and the widest path to it while the force is already held
(every posture on it holding the force × the margin).

The push point is the scenario's `pushes[0].point_m` (the last link's frame; default 0.1 m along
x). A scenario starts at the best posture with `arm.start_at: best_for_force` and
`arm.start_force_N: [FX, FY, FZ]`. Bad input exits 2 with one line.
"""

import sys

import numpy as np

from kernel_drake.apps.cli import ArgumentParser, add_set_argument, run_guarded
from kernel_drake.apps.launch import lazy
from kernel_drake.config import InputError, attached
from kernel_drake.data import scenario_file
from kernel_drake.sim.scenario import PushConfig, load_scenario

capacity = lazy("kernel_drake.kinematics.capacity")
reach = lazy("kernel_drake.kinematics.reach")
arms = lazy("kernel_drake.robot.arm")


def main(argv=None, prog: str = "best_posture") -> int:
    """The `kernel-drake best-posture` command: parse `argv`, run, return the exit code."""
    parser = ArgumentParser(prog=prog, description=__doc__)
    parser.add_argument("scenario", help="a scenario file or a shipped scenario's name")
    parser.add_argument("--force", type=float, nargs=3, required=True, metavar=("FX", "FY", "FZ"),
                        help="the force on the last link (N, world frame)")  # fmt: skip
    parser.add_argument("--margin", type=float,
                        help="the path's postures hold the force × this (default: kernel_drake.kinematics.reach.MARGIN)")  # fmt: skip
    add_set_argument(parser)
    args = parser.parse_args(argv)
    return run_guarded(prog, lambda: report(args.scenario, np.array(args.force), args.margin, overrides=args.set))


def report(path, force_W, margin: float | None, *, overrides=()) -> int:
    """Print the best posture for `force_W` (N, W) on the start's self-motion of the scenario at
    `path`, its limit against the start's, and the widest path under the force; returns 0."""
    if not (np.isfinite(force_W).all() and np.linalg.norm(force_W) > 0):
        raise InputError(f"--force: expected a finite, nonzero force, got {list(force_W)}")
    if margin is not None and not (np.isfinite(margin) and margin >= 1.0):
        raise InputError(f"--margin: must be at least 1, got {margin}")
    scenario = load_scenario(scenario_file(path), overrides=overrides)
    margin = reach.MARGIN if margin is None else margin
    arm = arms.load_arm(**scenario.arm.model_arguments())
    with attached(scenario.source):
        independent = scenario.kernel.independent_indices(arm)
        q0 = scenario.arm.start(arm)
    point = scenario.pushes[0].point_m if scenario.pushes else PushConfig().point_m
    terms = reach.ManifoldTerms.of(arm, capacity.self_motion_postures(arm, q0, independent), point)
    anywhere = reach.best_posture(arm, q0, independent, force_W, point, margin=0.0, terms=terms)
    held = reach.best_posture(arm, q0, independent, force_W, point, margin=margin, terms=terms)
    magnitude = float(np.linalg.norm(force_W))
    a, h = anywhere.plan, held.plan
    names = ", ".join(arm.joint_names[j] for j in independent)
    print(f"{path}: force {list(map(float, force_W))} N ({magnitude:.4g} N), push point {list(point)} m; "
          f"{len(terms.motion.postures_rad)} samples of the self-motion through q0 ({names})")  # fmt: skip
    print(f"start q0_rad: {np.round(q0, 4).tolist()}  static limit {a.start_limit_N:.4g} N")
    print(f"best posture (pre-positioned, before the force): {np.round(anywhere.posture_rad, 4).tolist()}  "
          f"static limit {a.limit_N:.4g} N = {a.limit_N / a.start_limit_N:.4f} × q0's")  # fmt: skip
    if magnitude > a.start_limit_N:
        print(f"under the force: q0 does not hold {magnitude:.4g} N (its limit {a.start_limit_N:.4g} N)")
    if h.moves:
        print(f"under the force (every posture on the way ≥ {margin:g} × {magnitude:.4g} N): {len(h.path) - 1} steps "
              f"to {np.round(held.posture_rad, 4).tolist()}, limit {h.limit_N:.4g} N = "
              f"{h.limit_N / h.start_limit_N:.4f} × q0's, the path's smallest {h.bottleneck_N:.4g} N")  # fmt: skip
    else:
        print(f"under the force: no path improves q0's limit by more than {reach.MIN_GAIN:.0%}: stand still")
    print(f"arm.start_at: best_for_force, arm.start_force_N: {list(map(float, force_W))} starts the scenario there")
    return 0


if __name__ == "__main__":
    sys.exit(main())
