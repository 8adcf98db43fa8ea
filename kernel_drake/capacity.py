"""Static force limits: the largest push an arm can hold, at a posture and along its self-motion.

A push F·d (F ≥ 0 in N, d a unit direction in the world frame W) on the point p of the last link
(the scenario's `pushes[0].point_m`, in the last link's frame) is held at configuration q when
the joint torques it needs stay inside the effort limits τ_max:

    τ(F) = g(q) − J_p(q)ᵀ·d·F,     |τ_j(F)| ≤ τ_max,j for every joint j,

with g(q) the torque that holds the arm against gravity (−`CalcGravityGeneralizedForces`) and
J_p the 3×n translational Jacobian of p in W. This is the torque the servo delivers in
equilibrium however it splits it between its gravity term, the force feedforward (through the
sensor-frame or last-link Jacobian, `kernel_drake.servo`) and its PD correction, so the static
limit depends on the push point, not on the feedforward frame. Each joint is linear in F, so the
limit has a closed form (`static_limit_N`): with a_j = (J_pᵀ d)_j,

    F_j = (g_j + τ_max,j)/a_j  (a_j > 0),   (g_j − τ_max,j)/a_j  (a_j < 0),   ∞  (a_j = 0),

and F* = min_j F_j (0 when gravity alone already exceeds a limit). It equals the extent along −d
of the force polytope {f : −τ_max − g ≤ J_pᵀ f ≤ τ_max − g} of the force f = −F·d the arm
exerts (tests/test_capacity.py checks it against pycapacity).

**Along the self-motion manifold** (`self_motion_postures`): the configurations through q0 with
the same tool pose, walked from q0 along each kernel direction D[:, k] (D[independent] = I, the
kernel law's `KernelSolver`), both ways, in steps of `step_rad` of the independent joint k, each
step a midpoint step followed by one Gauss-Newton pull back onto the tool pose
(`kernel_drake.manifold.correct_to_pose`), stopping short of a joint limit (`margin_rad`) or a
singular configuration. Kernel dimension m = 1 gives a curve; m = 2 (the 8-joint arm) a grid (a
walk along the second direction from every point of the first walk); `best_postures` takes, per
direction, the sample with the largest limit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable

from kernel_drake.manifold import correct_to_pose
from kernel_drake.sensibility import KernelSolver, SingularConfigurationError, jacobian, jacobian_metrics

STEP_RAD = 0.05  # walk step of an independent joint along the manifold
MAX_STEPS = 60  # per walk and sense (3 rad at the default step)
MARGIN_RAD = 0.05  # stop this far short of a joint limit (the kernel law's default)
MIN_SINGULAR_VALUE = 0.01  # stop where σ_min of the tool Jacobian drops below this (the kernel law's default)
MAX_POSE_ERROR = 1e-6  # a sample off the tool pose by more than this (rad and m, norm) ends its walk


def push_jacobian_W(arm, q, point_m) -> np.ndarray:
    """J_p (3×n, m/rad): the translational Jacobian, in W, of the point `point_m` of the last link (its frame)."""
    plant, context = arm.plant, arm.context
    plant.SetPositions(context, q)
    frame = arm.last_body.body_frame()
    return plant.CalcJacobianTranslationalVelocity(
        context, JacobianWrtVariable.kV, frame, np.asarray(point_m, float), arm.world_frame, arm.world_frame
    )


def limits_from_terms(J_p, g_Nm, effort_Nm, directions_W) -> np.ndarray:
    """F* (N) per direction (rows of `directions_W`, k×3 unit vectors) from J_p (3×n), g (n), τ_max (n)."""
    a = J_p.T @ np.atleast_2d(directions_W).T  # n×k: τ_j(F) = g_j − a_j·F
    g, tau = np.asarray(g_Nm, float)[:, None], np.asarray(effort_Nm, float)[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(a > 0, (g + tau) / a, np.where(a < 0, (g - tau) / a, np.inf))
    limit = np.nan_to_num(ratio, nan=np.inf, posinf=np.inf).min(axis=0)
    if (np.abs(g) > tau).any():  # gravity alone is beyond a limit: no push is held
        return np.zeros(a.shape[1])
    return np.maximum(limit, 0.0)


def static_limits_N(arm, q, directions_W, point_m) -> np.ndarray:
    """F* (N) at configuration q (rad) for each unit direction (k×3, W) of a push at `point_m`."""
    return limits_from_terms(
        push_jacobian_W(arm, q, point_m), arm.gravity_torque_Nm(q), arm.effort_limit_Nm, directions_W
    )


def static_limit_N(arm, q, direction_W, point_m) -> float:
    """F* (N) for one unit direction (3, W)."""
    return float(static_limits_N(arm, q, np.asarray(direction_W, float)[None, :], point_m)[0])


def _step(arm, q, column, h, solve, X_ref):
    """One midpoint step of length h of the independent joint along D[:, column], pulled back onto X_ref."""
    mid = q + 0.5 * h * solve(jacobian(arm, q), check=True)[:, column]
    q_next = q + h * solve(jacobian(arm, mid), check=True)[:, column]
    return correct_to_pose(arm, q_next, X_ref)


def _admissible(arm, q, error, margin_rad, min_singular_value) -> bool:
    inside = bool(((q >= arm.q_lower_rad + margin_rad) & (q <= arm.q_upper_rad - margin_rad)).all())
    return inside and error <= MAX_POSE_ERROR and jacobian_metrics(jacobian(arm, q))[0] >= min_singular_value


def walk(arm, q0, independent, column, *, step_rad=STEP_RAD, max_steps=MAX_STEPS, margin_rad=MARGIN_RAD,
         min_singular_value=MIN_SINGULAR_VALUE) -> np.ndarray:  # fmt: skip
    """The self-motion curve through q0 along the independent joint `column`: rows of postures
    (rad), from the far end of the negative walk through q0 to the far end of the positive one."""
    solve, X_ref = KernelSolver(arm.n, independent), arm.tool_pose(q0)
    sides = []
    for sense in (-1.0, 1.0):
        q, side = np.asarray(q0, float), []
        for _ in range(max_steps):
            try:
                q, error = _step(arm, q, column, sense * step_rad, solve, X_ref)
            except SingularConfigurationError:
                break
            if not _admissible(arm, q, error, margin_rad, min_singular_value):
                break
            side.append(q)
        sides.append(side)
    return np.array([*reversed(sides[0]), np.asarray(q0, float), *sides[1]])


@dataclass(frozen=True)
class SelfMotion:
    """Samples of the self-motion manifold through q0: `postures_rad` (N×n, row `start` is q0) and
    `offsets_rad` (N×m: each sample's independent joints minus q0's)."""

    postures_rad: np.ndarray
    offsets_rad: np.ndarray
    start: int


def self_motion_postures(arm, q0, independent, **walk_options) -> SelfMotion:
    """The manifold's samples (module docstring): a curve for one independent joint, a grid for two."""
    independent = list(independent)
    if len(independent) > 2:
        raise ValueError(f"self_motion_postures samples kernel dimensions 1 and 2, not {len(independent)}")
    rows = walk(arm, q0, independent, 0, **walk_options)
    if len(independent) == 2:
        rows = np.vstack([walk(arm, q, independent, 1, **walk_options) for q in rows])
    q0 = np.asarray(q0, float)
    start = int(np.argmin(np.abs(rows - q0).sum(axis=1)))
    return SelfMotion(rows, rows[:, independent] - q0[independent], start)


@dataclass(frozen=True)
class StaticEnvelope:
    """Per direction (k rows of `directions_W`): the limit at q0 (N), the best sample's limit (N)
    and its posture (k×n, rad)."""

    directions_W: np.ndarray
    at_q0_N: np.ndarray
    best_N: np.ndarray
    best_q_rad: np.ndarray


def best_postures(arm, motion: SelfMotion, directions_W, point_m) -> StaticEnvelope:
    """For each direction, the sample of `motion` with the largest static limit."""
    directions_W = np.atleast_2d(np.asarray(directions_W, float))
    limits = np.array([static_limits_N(arm, q, directions_W, point_m) for q in motion.postures_rad])
    best = limits.argmax(axis=0)
    return StaticEnvelope(directions_W, limits[motion.start], limits[best, np.arange(len(best))],
                          motion.postures_rad[best])  # fmt: skip
