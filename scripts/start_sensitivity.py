"""How much do the paper's predicted numbers depend on the start configuration it does not give?

For seeded random postures of the kind `scripts/choose_start.py` chooses from (tool in front at
working height, the kernel pairing the paper reports), calibrate the q7 rate so that one kernel
trajectory drifts 0.1846 rad in 3 s (as for our start), then compute, kinematically (the
theoretical trajectories of `KernelTrajectorySource`, planned anchors), the single trajectory's
position error and the three-trajectory orientation error. Prints their spread (5th-95th
percentiles) beside the paper's numbers and ours.
"""

import argparse

import numpy as np
from scipy.optimize import brentq

from kernel_drake.arm import PAPER_START_Q_RAD, load_arm
from kernel_drake.monitor import pose_error
from kernel_drake.sensibility import SingularConfigurationError, jacobian, kernel_direction_from_jacobian

PAPER = {"orientation_1_rad": 0.1846, "position_1_mm": (7.263, 4.43, 4.21), "orientation_3_rad": 0.0454}


def planned_errors(arm, q0, rate, *, segments, duration_s=3.0, samples_per_segment=30):
    """(max orientation error rad, max |position error| per axis mm) of planned kernel segments."""
    X0 = arm.tool_pose(q0)
    q = np.array(q0, float)
    worst_angle, worst_p = 0.0, np.zeros(3)
    step = duration_s / segments
    for _ in range(segments):
        D = kernel_direction_from_jacobian(jacobian(arm, q), [6]).ravel()
        for s in np.linspace(0.0, step, samples_per_segment + 1)[1:]:
            angle, _, dp = pose_error(X0, arm.tool_pose(q + s * rate * D))
            worst_angle, worst_p = max(worst_angle, angle), np.maximum(worst_p, np.abs(dp) * 1e3)
        q = q + step * rate * D
    return worst_angle, worst_p


def run(*, samples: int = 200, seed: int = 5):
    arm = load_arm()
    rng = np.random.default_rng(seed)
    rows = []
    while len(rows) < samples:
        sign = rng.choice([-1.0, 1.0], size=3)
        q0 = np.array([0.0, rng.uniform(0.2, 0.6), rng.uniform(0.2, 0.8), sign[0] * rng.uniform(0.3, 1.0),
                       sign[1] * rng.uniform(0.4, 1.2), sign[2] * rng.uniform(0.3, 0.8), rng.uniform(0.3, 0.8)])
        p = arm.tool_pose(q0).translation()
        if not (p[0] > 0.3 and 0.1 < p[2] < 0.4):
            continue
        try:
            k = kernel_direction_from_jacobian(jacobian(arm, q0), [6]).ravel()
            if not (abs(k[0]) < 0.05 and k[1] * k[2] < 0 and min(abs(k[3]), abs(k[5])) > 0.2 and abs(k[4]) > 0.5
                    and np.abs(k).max() <= 1.5):
                continue
            rate = brentq(lambda w: planned_errors(arm, q0, w, segments=1)[0] - PAPER["orientation_1_rad"], 0.02, 1.0)
            _, p1 = planned_errors(arm, q0, rate, segments=1)
            a3, _ = planned_errors(arm, q0, rate, segments=3)
        except (SingularConfigurationError, ValueError):
            continue
        rows.append((*p1, a3))
    rows = np.array(rows)
    ours_rate = brentq(lambda w: planned_errors(arm, np.array(PAPER_START_Q_RAD), w, segments=1)[0] - 0.1846, 0.02, 1.0)
    _, ours_p = planned_errors(arm, np.array(PAPER_START_Q_RAD), ours_rate, segments=1)
    ours_a3, _ = planned_errors(arm, np.array(PAPER_START_Q_RAD), ours_rate, segments=3)
    lo, med, hi = np.percentile(rows, [5, 50, 95], axis=0)
    names = ["position error X, 1 traj. (mm)", "position error Y, 1 traj. (mm)", "position error Z, 1 traj. (mm)",
             "orientation error, 3 traj. (rad)"]
    paper = [*PAPER["position_1_mm"], PAPER["orientation_3_rad"]]
    ours = [*ours_p, ours_a3]
    print(f"{len(rows)} start configurations, each with its own calibrated q7 rate")
    print("| quantity | paper | ours (our start) | 5th percentile | median | 95th percentile |")
    print("|---|---|---|---|---|---|")
    for i, name in enumerate(names):
        print(f"| {name} | {paper[i]:.4g} | {ours[i]:.4g} | {lo[i]:.4g} | {med[i]:.4g} | {hi[i]:.4g} |")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--samples", type=int, default=200)
    parser.add_argument("--seed", type=int, default=5)
    args = parser.parse_args(argv)
    run(samples=args.samples, seed=args.seed)


if __name__ == "__main__":
    main()
