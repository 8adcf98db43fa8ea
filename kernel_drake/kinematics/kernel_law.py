"""The kernel law at an anchor: the self-motion's direction, the rule that holds it, and the anchor.

The paper's law (section 5: "a linear law of variation of the independent parameter q7"): the
independent joints move at constant rates ω (rad/s) and the others follow the kernel of
system (3), q̇ = D·ω with D (n×m) the kernel direction of the Jacobian [L; A] at the anchor,
D[independent] = I (`kernel_drake.kinematics.sensibility.KernelSolver`).

**The hold rule** (`LinearKernelLaw.direction`), one for every trajectory source: at an anchor the
self-motion holds (q̇_d = 0) when

1. ``SINGULAR``: the smallest singular value σ_min of the 6×n Jacobian is below
   `min_singular_value`, its kernel is not (n − 6)-dimensional, or the dependent joints' 6×6
   block cannot be solved;
2. ``TURNING_POINT``: D points against the previous anchor's direction (an independent joint's
   share changed sign: continuing would silently reverse the self-motion);
3. ``VELOCITY_LIMIT``: a joint rate |D·ω| exceeds its limit;

and within a segment it stops `limit_margin_rad` short of the first joint position limit
(``JOINT_LIMIT``, `time_to_limit`).

**The anchor** (`Anchor`): one value type for where and when a segment starts and why it holds,
packed into one discrete-state vector of the trajectory sources (their `anchor` output port and
log) and unpacked from logs by the same class.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

import numpy as np

from kernel_drake.kinematics.sensibility import (
    KernelSolver,
    SingularConfigurationError,
    continue_direction,
    jacobian,
    jacobian_metrics,
)


class HoldReason(IntEnum):
    """Why the self-motion of a trajectory source holds (MOVING: it does not)."""

    MOVING = 0
    SINGULAR = 1
    TURNING_POINT = 2
    VELOCITY_LIMIT = 3
    JOINT_LIMIT = 4

    @property
    def text(self) -> str:
        return _HOLD_TEXT[self]


_HOLD_TEXT = {
    HoldReason.MOVING: "moving",
    HoldReason.SINGULAR: "held: near a singular configuration",
    HoldReason.TURNING_POINT: "held: turning point of the independent joints",
    HoldReason.VELOCITY_LIMIT: "held: the kernel direction exceeds a joint velocity limit",
    HoldReason.JOINT_LIMIT: "stopped short of a joint position limit",
}


def time_to_limit(q_a, qdot, lower, upper, margin) -> float:
    """Time (s) until q_a + t·qdot first comes within `margin` of a position limit (inf if never)."""
    room = np.where(qdot > 0, upper - margin - q_a, lower + margin - q_a)
    t = np.divide(room, qdot, out=np.full(q_a.shape, np.inf), where=qdot != 0)
    return float(max(0.0, t.min()))


@dataclass(frozen=True)
class Anchor:
    """Where and when a segment of the desired trajectory starts (angles rad, times s).

    q_d(t) = q + min(t − t, t_stop)·qdot; `qdot` is D·ω while moving, 0 when held.
    """

    q_rad: np.ndarray
    qdot_rad_per_s: np.ndarray
    t_s: float
    count: int  # anchors taken so far (the first, at q0, is 1)
    status: HoldReason
    t_stop_s: float  # the segment stops this long after t_s (a joint limit); inf: never
    sigma_min: float  # of the 6×n Jacobian at the anchor
    kernel_dimension: int  # n − rank of that Jacobian

    # Offsets after [q (n), qdot (n)] in the packed vector.
    T, COUNT, STATUS, T_STOP, SIGMA_MIN, KERNEL_DIMENSION = range(6)

    @staticmethod
    def size(n: int) -> int:
        """Length of the packed vector for n joints."""
        return 2 * n + 6

    def to_vector(self) -> np.ndarray:
        """The anchor packed in one vector: q (rad), qdot (rad/s), then t (s), count, status, t_stop (s),
        σ_min and the kernel dimension (`size(n)` long)."""
        return np.concatenate(
            [
                self.q_rad,
                self.qdot_rad_per_s,
                [self.t_s, self.count, int(self.status), self.t_stop_s, self.sigma_min, self.kernel_dimension],
            ]
        )

    @staticmethod
    def from_vector(v: np.ndarray, n: int) -> Anchor:
        """The anchor of the packed vector `v` of n joints (the inverse of `to_vector`)."""
        tail = v[2 * n :]
        return Anchor(
            np.array(v[:n]),
            np.array(v[n : 2 * n]),
            float(tail[0]),
            int(tail[1]),
            HoldReason(int(tail[2])),
            float(tail[3]),
            float(tail[4]),
            int(tail[5]),
        )

    @staticmethod
    def columns(log: np.ndarray, n: int) -> dict:
        """The named columns of a log of packed anchors (one row per sample)."""
        tail = log[:, 2 * n :]
        return {
            "anchor_q_rad": log[:, :n],
            "anchor_time_s": tail[:, Anchor.T],
            "anchor_count": tail[:, Anchor.COUNT],
            "anchor_status": tail[:, Anchor.STATUS],
            "anchor_stop_s": tail[:, Anchor.T_STOP],
            "sigma_min": tail[:, Anchor.SIGMA_MIN],
            "kernel_dimension": tail[:, Anchor.KERNEL_DIMENSION],
        }

    def status_at(self, t_s: float) -> HoldReason:
        """The status at time t_s: JOINT_LIMIT once a moving segment has reached its stop."""
        return _status_at(self.status, t_s - self.t_s, self.t_stop_s)

    @staticmethod
    def packed_status_at(v: np.ndarray, n: int, t_s: float) -> HoldReason:
        """`status_at(t_s)` of the packed anchor `v` (n joints), read by index without unpacking it."""
        tail = 2 * n
        return _status_at(HoldReason(int(v[tail + Anchor.STATUS])), t_s - v[tail + Anchor.T], v[tail + Anchor.T_STOP])


def _status_at(status: HoldReason, since_anchor_s: float, t_stop_s: float) -> HoldReason:
    """A segment's status `since_anchor_s` after its anchor: JOINT_LIMIT once a moving one reaches its stop."""
    if status == HoldReason.MOVING and since_anchor_s >= t_stop_s:
        return HoldReason.JOINT_LIMIT
    return status


class LinearKernelLaw:
    """The paper's linear law on the independent joints, with the hold rule of the module docstring.

    `arm`: a `kernel_drake.robot.arm.Arm`; `independent`: position indices of the n − 6 independent
    joints; `rate_rad_per_s`: their rates ω; `v_limit_rad_per_s`: per-joint rate limits (default:
    the model's velocity limits).
    """

    def __init__(
        self,
        arm,
        independent,
        rate_rad_per_s,
        *,
        min_singular_value: float = 0.0,
        limit_margin_rad: float = 0.0,
        v_limit_rad_per_s=None,
    ):
        self.arm = arm
        self.independent = list(independent)
        self.n, self.m = arm.n, len(self.independent)
        self.omega = np.asarray(rate_rad_per_s, float)
        self.min_singular_value = min_singular_value
        self.limit_margin_rad = limit_margin_rad
        self.v_limit = arm.v_limit_rad_per_s if v_limit_rad_per_s is None else np.asarray(v_limit_rad_per_s, float)
        self.lower, self.upper = arm.q_lower_rad, arm.q_upper_rad
        self.solve = KernelSolver(self.n, self.independent)

    def jacobian_hold(self, J) -> tuple[HoldReason, tuple[float, int]]:
        """Rule 1 on a Jacobian alone: (SINGULAR or MOVING, (σ_min, kernel dimension))."""
        metrics = jacobian_metrics(J)
        singular = metrics[0] < self.min_singular_value or metrics[1] != self.n - 6
        return (HoldReason.SINGULAR if singular else HoldReason.MOVING), metrics

    def direction(self, q, D_previous=None) -> tuple[np.ndarray, HoldReason, tuple[float, int]]:
        """(D, hold reason, (σ_min, kernel dimension)) at q; D is D_previous (or zeros) when held."""
        hold = D_previous if D_previous is not None else np.zeros((self.n, self.m))
        reason, metrics = self.jacobian_hold(J := jacobian(self.arm, q))
        if reason != HoldReason.MOVING:
            return hold, reason, metrics
        try:
            # σ_min and the rank are checked above, so the solve needs no check of its own; an
            # independent joint that barely moves along SF_0 shows up as a too-fast D below.
            D = self.solve(J)
        except SingularConfigurationError:
            return hold, HoldReason.SINGULAR, metrics
        try:
            D = continue_direction(D, D_previous)
        except SingularConfigurationError:
            return hold, HoldReason.TURNING_POINT, metrics
        if not self.within_velocity_limits(D):
            return hold, HoldReason.VELOCITY_LIMIT, metrics
        return D, HoldReason.MOVING, metrics

    def within_velocity_limits(self, D) -> bool:
        """True when every joint's rate |D·ω| (rad/s) is within its limit (False for a NaN)."""
        return bool((np.abs(D @ self.omega) <= self.v_limit).all())  # (a NaN fails it too)

    def time_to_limit(self, q_a, qdot) -> float:
        """Time (s) until q_a + t·qdot comes within the law's margin of a position limit (inf if never)."""
        return time_to_limit(q_a, qdot, self.lower, self.upper, self.limit_margin_rad)

    def anchor(self, q_a, t_s, count, status, D, metrics, omega=None) -> Anchor:
        """The anchor of a segment from q_a at t_s along D at rates omega (default: the law's ω;
        held: no motion)."""
        moving = status == HoldReason.MOVING
        qdot = D @ (self.omega if omega is None else np.asarray(omega, float)) if moving else np.zeros(self.n)
        t_stop = self.time_to_limit(q_a, qdot) if moving else 0.0
        return Anchor(np.asarray(q_a, float), qdot, t_s, count, HoldReason(status), t_stop, *metrics)

    def rollout_holds(self, q, *, duration_s: float, period_s: float) -> HoldReason:
        """Follow planned anchors from q for duration_s, re-anchored every period_s: the first hold
        reason met (MOVING if none), JOINT_LIMIT if a joint comes within the margin of a limit."""
        D_previous = None
        for _ in range(round(duration_s / period_s) + 1):
            D, reason, _ = self.direction(q, D_previous)
            if reason != HoldReason.MOVING:
                return reason
            qdot = D @ self.omega
            if self.time_to_limit(q, qdot) < period_s:
                return HoldReason.JOINT_LIMIT
            q, D_previous = q + period_s * qdot, D
        return HoldReason.MOVING
