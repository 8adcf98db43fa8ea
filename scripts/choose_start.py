"""Reproduce the choice of the paper experiments' start configuration (the paper gives none).

Criterion, fixed before any of the paper's error figures were compared: among postures of the
default arm with q1 = 0, the tool in front of the base (x > 0.3 m) at a working height
(0.1 m < z < 0.4 m), and a kernel that shows the joint pairing the paper reports (q1 almost
still, q2 and q3 opposite, q4 with q6, q5 with q7, no joint faster than 1.5 × q7), take the one
whose 6×7 Jacobian [L; A] has the largest smallest singular value (seeded random search), and
round it to 0.05 rad.
"""

import argparse

import numpy as np

from kernel_drake.arm import load_arm
from kernel_drake.sensibility import sensibility


def run(*, samples: int = 3000, seed: int = 2):
    arm = load_arm()
    rng = np.random.default_rng(seed)
    best = None
    for _ in range(samples):
        sign = rng.choice([-1.0, 1.0], size=3)
        q = np.array([0.0, rng.uniform(0.2, 0.6), rng.uniform(0.2, 0.8),
                      sign[0] * rng.uniform(0.3, 1.0), sign[1] * rng.uniform(0.4, 1.2),
                      sign[2] * rng.uniform(0.3, 0.8), rng.uniform(0.3, 0.8)])
        p = arm.tool_pose(q).translation()
        if not (p[0] > 0.3 and 0.1 < p[2] < 0.4):
            continue
        s = sensibility(arm, q)
        k = s.kernel_direction([6]).ravel()
        paired = (abs(k[0]) < 0.05 and k[1] * k[2] < 0 and min(abs(k[3]), abs(k[5])) > 0.2
                  and abs(k[4]) > 0.5 and np.abs(k).max() <= 1.5)
        if paired and (best is None or s.sigma_min > best[0]):
            best = (s.sigma_min, q)
    q = np.round(best[1] / 0.05) * 0.05 + 0.0
    return q, sensibility(arm, q)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--samples", type=int, default=3000)
    parser.add_argument("--seed", type=int, default=2)
    args = parser.parse_args(argv)
    q, s = run(samples=args.samples, seed=args.seed)
    print("start configuration (rad):", np.round(q, 3).tolist())
    print("smallest singular value of [L; A]:", round(s.sigma_min, 4))
    print("kernel direction (q7 at unit rate):", np.round(s.kernel_direction([6]).ravel(), 3).tolist())


if __name__ == "__main__":
    main()
