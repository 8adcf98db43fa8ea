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
re-checked.
"""

import argparse

import numpy as np

from kernel_drake.arm import MODELS_DIR, load_arm
from kernel_drake.scenario import CALIBRATED_Q7_RATE_RAD_PER_S
from kernel_drake.sensibility import SingularConfigurationError, kernel_direction_from_jacobian, sensibility

MODEL = MODELS_DIR / "arm8_8dof.urdf"
INDEPENDENT = ("joint3", "joint8")


def evaluate(arm, q, independent, omega):
    """(score, σ_min(J), σ_min(J_dep), max |D·ω|, D) at q, or None if q fails the criterion."""
    p = arm.tool_pose(q).translation()
    if not (p[0] > 0.35 and 0.1 < p[2] < 0.4):
        return None
    s = sensibility(arm, q)
    try:
        D = kernel_direction_from_jacobian(s.jacobian, independent)
    except SingularConfigurationError:
        return None
    if np.abs(D).max() > 2.0:
        return None
    dependent = [j for j in range(arm.n) if j not in independent]
    sigma_dep = float(np.linalg.svd(s.jacobian[:, dependent], compute_uv=False)[-1])
    qdot = D @ omega
    R0 = arm.tool_pose(q).rotation()
    drift = 0.0
    for t in np.linspace(0.0, 3.0, 31):
        qt = q + t * qdot
        if np.any(qt < arm.q_lower_rad + 0.3) or np.any(qt > arm.q_upper_rad - 0.3):
            return None
        if sensibility(arm, qt).sigma_min < 0.1:
            return None
        drift = max(drift, R0.inverse().multiply(arm.tool_pose(qt).rotation()).ToAngleAxis().angle())
    if drift > 0.1:
        return None
    return min(s.sigma_min, sigma_dep), s.sigma_min, sigma_dep, float(np.abs(qdot).max()), D, drift


def run(*, samples: int = 8000, seed: int = 0):
    arm = load_arm(MODEL)
    independent = [arm.joint_index(name) for name in INDEPENDENT]
    rate = CALIBRATED_Q7_RATE_RAD_PER_S
    rng = np.random.default_rng(seed)
    best = None
    for _ in range(samples):
        q = np.array([0.0, rng.uniform(0.1, 0.8), rng.uniform(-0.8, 0.8), rng.uniform(0.1, 1.2),
                      rng.uniform(-1.0, 1.0), rng.choice([-1.0, 1.0]) * rng.uniform(0.4, 1.2),
                      rng.uniform(-1.0, 1.0), rng.uniform(-0.8, 0.8)])
        for sense in (1.0, -1.0):
            omega = np.array([rate, sense * rate])
            result = evaluate(arm, q, independent, omega)
            if result is not None and (best is None or result[0] > best[0][0]):
                best = (result, q, omega)
    q, omega = np.round(best[1] / 0.05) * 0.05 + 0.0, best[2]
    result = evaluate(arm, q, independent, omega)
    if result is None:
        raise RuntimeError(f"the rounded start {q.tolist()} fails the criterion")
    return arm, q, omega, result


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--samples", type=int, default=8000)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    arm, q, omega, (_, sigma, sigma_dep, speed, D, drift) = run(samples=args.samples, seed=args.seed)
    print("start configuration (rad):", np.round(q, 3).tolist())
    print(f"rates of {', '.join(INDEPENDENT)} (rad/s):", np.round(omega, 5).tolist())
    print("tool position in W (m):", np.round(arm.tool_pose(q).translation(), 4).tolist())
    print("smallest singular value of [L; A]:", round(sigma, 4))
    print("smallest singular value of the dependent 6x6 block:", round(sigma_dep, 4))
    print(f"kernel directions (joints {', '.join(INDEPENDENT)} at unit rate), as columns:")
    print(np.round(D, 3))
    print("fastest joint at these rates (rad/s):", round(speed, 4))
    print("largest tool orientation error along the 3 s kernel line (rad):", round(drift, 4))


if __name__ == "__main__":
    main()
