"""Static force limits: the largest push an arm can hold, at a posture and along its self-motion.

A push F·d (F ≥ 0 in N, d a unit direction in the world frame W) on the point p of the last link
(the scenario's `pushes[0].point_m`, in the last link's frame) is held at configuration q when
the joint torques it needs stay inside the effort limits τ_max:

    τ(F) = g(q) − J_p(q)ᵀ·d·F,     |τ_j(F)| ≤ τ_max,j for every joint j,

with g(q) the torque that holds the arm against gravity (−`CalcGravityGeneralizedForces`) and
J_p the 3×n translational Jacobian of p in W. This is the torque the servo delivers in
equilibrium however it splits it between its gravity term, the force feedforward (through the
sensor-frame or last-link Jacobian, `kernel_drake.systems.servo`) and its PD correction, so the static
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
(`kernel_drake.kinematics.manifold.correct_to_pose`), stopping short of a joint limit (`margin_rad`) or a
singular configuration. Kernel dimension m = 1 gives a curve; m = 2 (the 8-joint arm) a grid (a
walk along the second direction from every point of the first walk); `best_postures` takes, per
direction, the sample with the largest limit.

**What a margin-climbing law can reach** (`StaticEnvelope.climb_N`): a law that moves along SF_0
up the gradient of the posture's strength (the force-aware law, `kernel_drake.kinematics.force_aware`) can at
most reach the local maximum of the static limit that ascent from q0 leads to, not the global best
behind a valley. Per direction, `climb` ascends on the samples: from q0 to the neighbour with the
largest limit (neighbours: samples within `NEIGHBOUR_STEPS` walk steps in every independent joint;
a curve's two adjacent samples, a grid's eight) while it is larger, and stops at a sample whose
neighbours are all lower or equal. Its limit lies between q0's and the best one; `climb_offset_rad`
is how far (the norm of the independent joints' offsets, rad) the law has to self-move for it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable
from scipy.spatial import cKDTree

from kernel_drake.kinematics.law_config import MAX_STEPS, STEP_RAD
from kernel_drake.kinematics.manifold import correct_to_pose
from kernel_drake.kinematics.sensibility import KernelSolver, SingularConfigurationError, jacobian, jacobian_metrics

MARGIN_RAD = 0.05  # stop this far short of a joint limit (the kernel law's default)
MIN_SINGULAR_VALUE = 0.01  # stop where σ_min of the tool Jacobian drops below this (the kernel law's default)
MAX_POSE_ERROR = 1e-6  # a sample off the tool pose by more than this (rad and m, norm) ends its walk
NEIGHBOUR_STEPS = 1.5  # samples this many walk steps apart (in every independent joint) are neighbours


def push_jacobian_W(arm, q, point_m) -> np.ndarray:
    """J_p (3×n, m/rad): the translational Jacobian, in W, of the point `point_m` of the last link (its frame)."""
    plant, context = arm.plant, arm.context
    plant.SetPositions(context, *arm.instance_args, q)
    frame = arm.last_body.body_frame()
    return plant.CalcJacobianTranslationalVelocity(
        context, JacobianWrtVariable.kV, frame, np.asarray(point_m, float), arm.world_frame, arm.world_frame
    )[:, : arm.n]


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
    """Samples of the self-motion manifold through q0: `postures_rad` (N×n, row `start` is q0),
    `offsets_rad` (N×m: each sample's independent joints minus q0's) and the walk's `step_rad`."""

    postures_rad: np.ndarray
    offsets_rad: np.ndarray
    start: int
    step_rad: float = STEP_RAD

    def neighbours(self) -> np.ndarray:
        """N×K sample indices: each sample's neighbours (module docstring), padded with −1."""
        tree = cKDTree(self.offsets_rad)
        pairs = tree.query_pairs(NEIGHBOUR_STEPS * self.step_rad, p=np.inf, output_type="ndarray")
        lists = [[] for _ in range(len(self.offsets_rad))]
        for i, j in pairs:
            lists[i].append(j)
            lists[j].append(i)
        table = np.full((len(lists), max(map(len, lists), default=0) or 1), -1, dtype=int)
        for i, row in enumerate(lists):
            table[i, : len(row)] = row
        return table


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
    step = walk_options.get("step_rad", STEP_RAD)
    return SelfMotion(rows, rows[:, independent] - q0[independent], start, step)


@dataclass(frozen=True)
class StaticEnvelope:
    """Per direction (k rows of `directions_W`): the limit at q0 (N), the best sample's limit (N)
    and its posture (k×n, rad), the limit (N) and posture (k×n, rad) that ascent from q0 reaches
    (`climb`, module docstring) and that posture's offset from q0 (k, rad, norm over the
    independent joints)."""

    directions_W: np.ndarray
    at_q0_N: np.ndarray
    best_N: np.ndarray
    best_q_rad: np.ndarray
    climb_N: np.ndarray
    climb_q_rad: np.ndarray
    climb_offset_rad: np.ndarray


def climb(limits: np.ndarray, neighbours: np.ndarray, start: int) -> np.ndarray:
    """Per column of `limits` (N samples × k directions, N), the sample ascent from `start` stops at:
    each step to the neighbour (rows of `neighbours`, −1 padded) with the largest limit while it is
    strictly larger than the current one."""
    k = limits.shape[1]
    padded = np.vstack([limits, np.full((1, k), -np.inf)])  # index −1: no neighbour
    at = np.full(k, start)
    columns = np.arange(k)
    for _ in range(len(limits)):  # every step strictly rises: at most N steps
        candidates = neighbours[at]  # k×K
        values = padded[candidates, columns[:, None]]
        pick = values.argmax(axis=1)
        better = values[columns, pick] > limits[at, columns]
        if not better.any():
            break
        at = np.where(better, candidates[columns, pick], at)
    return at


def best_postures(arm, motion: SelfMotion, directions_W, point_m) -> StaticEnvelope:
    """For each direction, the sample of `motion` with the largest static limit and the one ascent
    from q0 reaches."""
    directions_W = np.atleast_2d(np.asarray(directions_W, float))
    limits = np.array([static_limits_N(arm, q, directions_W, point_m) for q in motion.postures_rad])
    columns = np.arange(limits.shape[1])
    best, top = limits.argmax(axis=0), climb(limits, motion.neighbours(), motion.start)
    return StaticEnvelope(directions_W, limits[motion.start], limits[best, columns], motion.postures_rad[best],
                          limits[top, columns], motion.postures_rad[top],
                          np.linalg.norm(motion.offsets_rad[top], axis=1))  # fmt: skip
