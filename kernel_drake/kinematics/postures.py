"""Seeded samplers of arm configurations (rad): uniform in the joint ranges, regular (away from
singular configurations), and the paper-style start postures from which the paper experiments'
start was chosen (`kernel-drake choose-start`, `kernel-drake start-sensitivity`).
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator

import numpy as np

from kernel_drake.kinematics.sensibility import (
    SingularConfigurationError,
    jacobian,
    kernel_direction_from_jacobian,
    sensibility,
)


def uniform(arm, count: int, rng: np.random.Generator, *, fraction: float = 1.0) -> np.ndarray:
    """`count` configurations (rows) uniform in the centred `fraction` of each joint's range."""
    lo, hi = arm.q_lower_rad, arm.q_upper_rad
    mid, half = (lo + hi) / 2, (hi - lo) / 2 * fraction
    return mid + half * rng.uniform(-1.0, 1.0, size=(count, arm.n))


def regular(arm, count: int, seed: int, *, min_sigma: float = 1e-3) -> list[np.ndarray]:
    """`count` configurations uniform in the joint limits whose 6×n Jacobian has σ_min > min_sigma."""
    return list(itertools.islice(regular_postures(arm, seed, min_sigma=min_sigma), count))


def regular_postures(arm, seed: int, *, min_sigma: float = 1e-3) -> Iterator[np.ndarray]:
    """The configurations of `regular`, one at a time, without end (the first `count` are `regular`'s)."""
    rng = np.random.default_rng(seed)
    lo, hi = arm.q_lower_rad, arm.q_upper_rad
    while True:
        q = lo + (hi - lo) * rng.random(arm.n)
        if sensibility(arm, q).sigma_min > min_sigma:
            yield q


def paper_style_candidate(rng: np.random.Generator) -> np.ndarray:
    """A posture of the paper arm of the kind its start was chosen from (q1 = 0, elbow up, the
    wrist pitched by either sign), before the criterion of `is_paper_style`."""
    sign = rng.choice([-1.0, 1.0], size=3)
    return np.array(
        [
            0.0,
            rng.uniform(0.2, 0.6),
            rng.uniform(0.2, 0.8),
            sign[0] * rng.uniform(0.3, 1.0),
            sign[1] * rng.uniform(0.4, 1.2),
            sign[2] * rng.uniform(0.3, 0.8),
            rng.uniform(0.3, 0.8),
        ]
    )


def is_paper_style(arm, q) -> bool:
    """The start criterion, fixed before any of the paper's error figures were compared: the tool
    in front of the base (x > 0.3 m) at a working height (0.1 m < z < 0.4 m), and a kernel
    (q7 at unit rate) with the joint pairing the paper reports: q1 almost still, q2 and q3
    opposite, q4 with q6, q5 with q7, no joint faster than 1.5 × q7."""
    p = arm.tool_pose(q).translation()
    if not (p[0] > 0.3 and 0.1 < p[2] < 0.4):
        return False
    try:
        k = kernel_direction_from_jacobian(jacobian(arm, q), [6]).ravel()
    except SingularConfigurationError:
        return False
    return bool(
        abs(k[0]) < 0.05
        and k[1] * k[2] < 0
        and min(abs(k[3]), abs(k[5])) > 0.2
        and abs(k[4]) > 0.5
        and np.abs(k).max() <= 1.5
    )


def paper_style_postures(arm, rng: np.random.Generator, *, tries: int | None = None) -> Iterator[np.ndarray]:
    """Paper-style postures that meet the criterion, drawn from `rng` (`tries` candidates at most)."""
    drawn = 0
    while tries is None or drawn < tries:
        drawn += 1
        q = paper_style_candidate(rng)
        if is_paper_style(arm, q):
            yield q
