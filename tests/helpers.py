"""Shared by the tests: seeded configurations and subspace projectors."""

import numpy as np

from kernel_drake.sensibility import sensibility


def random_configurations(arm, count, seed):
    """Seeded configurations inside the joint limits whose stacked Jacobian is well away from rank 5."""
    rng = np.random.default_rng(seed)
    lo, hi = arm.q_lower_rad, arm.q_upper_rad
    found = []
    while len(found) < count:
        q = lo + (hi - lo) * rng.random(arm.n)
        if sensibility(arm, q).sigma_min > 1e-3:
            found.append(q)
    return found


def projector(basis):
    """Orthogonal projector on the span of an orthonormal basis (columns)."""
    return basis @ basis.T
