"""KernelTrajectorySource: the paper's kernel trajectories (section 3), re-anchored periodically.

Between anchors the desired motion is a straight line in joint space along the SF_0 direction D
computed at the anchor configuration q_a (time t_a), scaled so the independent joints follow
the paper's linear law at rates ω (rad/s):

    q_d(t) = q_a + s(t)·D·ω,   q̇_d = D·ω while moving,   q̈_d = 0,   s(t) = min(t − t_a, t_stop).

The first anchor is the start configuration q0 (the plant starts there). Each further anchor
"updates A and L": a periodic unrestricted-update event (every `period_s`; none if 0, which
gives one kernel trajectory for the whole run) takes a new anchor q_a and recomputes D there.
The anchor source:

* ``planned``: q_a = q_d(t) — trajectories generated in advance from the theoretical joints
  (the paper's experiments); q_d is continuous across anchors.
* ``measured``: q_a = q_measured(t) — the paper's proposed online generation; q_d restarts at
  the measured configuration (it jumps by the tracking error at that instant).
* ``projected``: q_a = q_d(t) + P·(q_measured − q_d(t)), P the orthogonal projector on SF_0 at
  q_d(t): the part of a push's deflection that preserves the tool pose is accepted (absorbed by
  hidden motion), the rest is resisted by the servo; q_d jumps only along the kernel.

With `pose_feedback_gain_per_s` = K > 0 (online anchors only) each anchor also moves by
−K·period·J⁺(q_m)·e(q_m), e the measured tool pose error: a discrete integral action that shifts
the desired configuration until the *measured* pose is the reference one, so that a joint a push
deflects is compensated by the others (its pair joint first), as the paper's conclusion hopes.
The kernel law still generates the self-motion; J⁺ only corrects.

With `integration="midpoint"` each segment follows the kernel direction at its predicted midpoint
q_a + (period/2)·D(q_a)·ω instead of at q_a (two Jacobians per anchor): the drift per segment
falls from O(Δs²) to O(Δs³), so the accumulated drift is ∝ period² instead of ∝ period.

Optionally (`manifold_iterations` > 0) each new anchor is first pulled back onto the
configurations with the reference tool pose X_ref (`kernel_drake.manifold.correct_to_pose`), so
the self-motion has no integration drift however long it runs; q_d then jumps by the drift
removed (the docstring of kernel_drake.manifold says what it costs and how it relates to the
pseudo-inverse the paper avoids).

Safety (a continuous plant ignores joint limits, so the desired trajectory must respect them):
at every anchor the source computes the smallest singular value σ_min of the 6×n Jacobian; it
holds still (q̇_d = 0, and stays held) when σ_min < `min_singular_value`, when the kernel cannot
be computed, when D would point against the previous direction (a turning point of the linear
law: continuity), or when D·ω exceeds a joint's velocity limit. Within a segment it stops short
of the first joint position limit by `limit_margin_rad` (t_stop).

State (discrete, written only by the events): the anchor [q_a (n), q̇_a = D·ω (n; 0 when held),
t_a, count, status, t_stop, σ_min, dim SF_0] and the direction D (n×m, column-major). The
kernel dimension is n − rank J (rank tolerance of kernel_drake.sensibility); when it is not
n − 6 the source holds, as it does below `min_singular_value`.
"""

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from kernel_drake.manifold import correct_to_pose, pose_error_vector, pseudo_inverse_step
from kernel_drake.sensibility import (
    SingularConfigurationError,
    continue_direction,
    KernelSolver,
    jacobian,
    jacobian_metrics,
)

MOVING, HELD_SINGULAR, HELD_TURNING_POINT, HELD_VELOCITY_LIMIT, STOPPED_AT_LIMIT = 0, 1, 2, 3, 4
STATUS_TEXT = {
    MOVING: "moving",
    HELD_SINGULAR: "held: near a singular configuration",
    HELD_TURNING_POINT: "held: turning point of the independent joints",
    HELD_VELOCITY_LIMIT: "held: the kernel direction exceeds a joint velocity limit",
    STOPPED_AT_LIMIT: "stopped short of a joint position limit",
}
# Offsets after [q_a, q̇_a] in the anchor state vector.
T_ANCHOR, COUNT, STATUS, T_STOP, SIGMA_MIN, KERNEL_DIM = range(6)


def time_to_limit(q_a, qdot, lower, upper, margin) -> float:
    """Time (s) until q_a + t·qdot first comes within `margin` of a position limit (inf if never)."""
    room = np.where(qdot > 0, upper - margin - q_a, lower + margin - q_a)
    t = np.divide(room, qdot, out=np.full(q_a.shape, np.inf), where=qdot != 0)
    return float(max(0.0, t.min()))


class AnchoredTrajectorySource(LeafSystem):
    """What the trajectory sources share: an anchor state [q_a, q̇_a, t_a, count, status, t_stop,
    σ_min, dim SF_0] and a direction state D, the input `q_measured` and the outputs
    `x_desired` = [q_a + min(t − t_a, t_stop)·q̇_a, q̇_a (0 from t_stop on)], `a_desired` (zero),
    `kernel_direction` and `anchor`. Subclasses write the states in their events."""

    def _set_kernel_law(self, arm, independent, rate_rad_per_s, min_singular_value: float) -> None:
        """What both laws are given: the arm, its independent joints with their rates ω (rad/s),
        and the smallest singular value of the Jacobian below which they hold."""
        self._arm = arm
        self._independent = list(independent)
        self._n, self._m = arm.n, len(self._independent)
        self._omega = np.asarray(rate_rad_per_s, float)
        self._min_sigma = min_singular_value

    def _declare_anchor_ports(self, anchor0, D0) -> None:
        n = self._n
        self._anchor = self.DeclareDiscreteState(anchor0)
        self._D = self.DeclareDiscreteState(D0.ravel(order="F"))
        self._q_port = self.DeclareVectorInputPort("q_measured", n)
        state = {self.time_ticket(), self.xd_ticket()}
        self.DeclareVectorOutputPort("x_desired", 2 * n, self._calc_x_desired, prerequisites_of_calc=state)
        self.DeclareVectorOutputPort("a_desired", n, lambda context, out: out.SetZero(),
                                     prerequisites_of_calc={self.nothing_ticket()})
        self.DeclareStateOutputPort("kernel_direction", self._D)
        self.DeclareStateOutputPort("anchor", self._anchor)

    def _unpack(self, context):
        a = context.get_discrete_state(self._anchor).get_value()
        D = context.get_discrete_state(self._D).get_value().reshape((self._n, self._m), order="F")
        return a[: self._n], a[2 * self._n:], D

    def desired(self, context):
        """(q_d, q̇_d) at the context's time."""
        value = np.empty(2 * self._n)
        self._write_desired(context, value)
        return value[: self._n], value[self._n:]

    def _write_desired(self, context, value) -> None:
        """value[:] = [q_d, q̇_d] at the context's time (runs at every servo sample)."""
        n = self._n
        a = context.get_discrete_state(self._anchor).get_value()
        elapsed = context.get_time() - a[2 * n + T_ANCHOR]
        t_stop = a[2 * n + T_STOP]
        if elapsed >= t_stop:
            value[:n] = a[:n] + t_stop * a[n:2 * n]
            value[n:] = 0.0
        else:
            value[:n] = a[:n] + elapsed * a[n:2 * n]
            value[n:] = a[n:2 * n]

    def _calc_x_desired(self, context, output: BasicVector):
        self._write_desired(context, output.get_mutable_value())


class KernelTrajectorySource(AnchoredTrajectorySource):
    """Input `q_measured` (n, rad; read by measured/projected anchors only); outputs
    `x_desired` (2n: q_d rad, q̇_d rad/s), `a_desired` (n, rad/s², zero), `kernel_direction`
    (n·m), `anchor` (2n + 6: q_a rad, q̇_a rad/s, t_a s, count, status, t_stop s, σ_min, dim SF_0)."""

    def __init__(self, arm, *, q0, independent, rate_rad_per_s, period_s: float = 0.0, anchor: str = "planned",
                 min_singular_value: float = 0.0, limit_margin_rad: float = 0.0, manifold_iterations: int = 0,
                 X_ref=None, integration: str = "euler", pose_feedback_gain_per_s: float = 0.0):
        super().__init__()
        self._set_kernel_law(arm, independent, rate_rad_per_s, min_singular_value)
        n = arm.n
        self._mode = anchor
        self._margin = limit_margin_rad
        self._iterations = manifold_iterations
        self._midpoint_step_s = period_s if integration == "midpoint" and period_s > 0 else 0.0
        self._pose_feedback = pose_feedback_gain_per_s * period_s  # per-anchor fraction of the correction
        self._X_ref = X_ref if X_ref is not None else arm.tool_pose(q0)
        self._lower, self._upper = arm.q_lower_rad, arm.q_upper_rad
        self._v_limit = arm.v_limit_rad_per_s
        self._solve = KernelSolver(n, self._independent)
        q0 = np.asarray(q0, float)
        D0, status, metrics = self._segment_direction(q0, None)
        if status == HELD_SINGULAR:
            raise SingularConfigurationError(
                f"singular start configuration (smallest singular value of the Jacobian {metrics[0]:.3g}, "
                f"kernel dimension {metrics[1]})")

        self._declare_anchor_ports(self._anchor_vector(q0, 0.0, 1, status, D0, metrics), D0)
        if period_s > 0:
            # Offset 0, like the servo's and the sensor's events, so that coinciding event times are
            # bit-identical and the integrator takes no extra sliver steps between them; the event
            # at t = 0 finds the start anchor there already and does nothing.
            self.DeclarePeriodicUnrestrictedUpdateEvent(period_sec=period_s, offset_sec=0.0, update=self._reanchor)

    def _direction(self, q, D_previous):
        """(D, status, (σ_min, dim SF_0)) at q; D is D_previous (or zeros) when the source must hold."""
        J = jacobian(self._arm, q)
        metrics = jacobian_metrics(J)
        hold = D_previous if D_previous is not None else np.zeros((self._n, self._m))
        if metrics[0] < self._min_sigma or metrics[1] != self._n - 6:
            return hold, HELD_SINGULAR, metrics
        try:
            # σ_min and the rank are checked above, so the direction needs no check of its own;
            # an independent joint that barely moves along SF_0 shows up as a too-fast D below.
            D = self._solve(J)
        except SingularConfigurationError:
            return hold, HELD_SINGULAR, metrics
        try:
            D = continue_direction(D, D_previous)
        except SingularConfigurationError:
            return hold, HELD_TURNING_POINT, metrics
        if not self._within_velocity_limits(D):
            return hold, HELD_VELOCITY_LIMIT, metrics
        return D, MOVING, metrics

    def _within_velocity_limits(self, D) -> bool:
        return bool((np.abs(D @ self._omega) <= self._v_limit).all())  # (a NaN fails it too)

    def _segment_direction(self, q, D_previous):
        """The direction of the segment that starts at q: the kernel direction at q (Euler, the
        paper's rule) or, with `integration="midpoint"`, at the segment's predicted midpoint."""
        D, status, metrics = self._direction(q, D_previous)
        if self._midpoint_step_s and status == MOVING:
            # Only the direction at the midpoint (its σ_min and limits were just checked nearby).
            try:
                D_mid = self._solve(jacobian(self._arm, q + 0.5 * self._midpoint_step_s * (D @ self._omega)))
            except SingularConfigurationError:
                return D, status, metrics
            if self._within_velocity_limits(D_mid) and float((D_mid * D).sum()) > 0:
                D = D_mid
        return D, status, metrics

    def _anchor_vector(self, q_a, t_a, count, status, D, metrics):
        qdot = D @ self._omega if status == MOVING else np.zeros(self._n)
        t_stop = time_to_limit(q_a, qdot, self._lower, self._upper, self._margin) if status == MOVING else 0.0
        return np.concatenate([q_a, qdot, [t_a, count, status, t_stop, *metrics]])

    def _reanchor(self, context, state):
        _, a, D = self._unpack(context)
        t = context.get_time()
        if a[STATUS] != MOVING or t <= a[T_ANCHOR]:
            return  # held (stay at the hold configuration), or anchored at this instant already
        q_d, _ = self.desired(context)
        if t - a[T_ANCHOR] >= a[T_STOP]:
            new = self._anchor_vector(q_d, t, a[COUNT], STOPPED_AT_LIMIT, D, (a[SIGMA_MIN], a[KERNEL_DIM]))
            state.get_mutable_discrete_state(self._anchor).set_value(new)
            return
        q_new = q_d
        if self._mode == "measured":
            q_new = np.array(self._q_port.Eval(context))
        elif self._mode == "projected":
            # The orthogonal projection of the deflection on span(D) = SF_0 at q_d.
            deflection = self._q_port.Eval(context) - q_d
            q_new = q_d + D @ np.linalg.solve(D.T @ D, D.T @ deflection)
        try:
            if self._iterations:
                q_new, _ = correct_to_pose(self._arm, q_new, self._X_ref, iterations=self._iterations)
            if self._pose_feedback:
                q_m = np.array(self._q_port.Eval(context))
                e_m = pose_error_vector(self._X_ref, self._arm.tool_pose(q_m))
                q_new = q_new - self._pose_feedback * pseudo_inverse_step(jacobian(self._arm, q_m), e_m)
        except SingularConfigurationError:
            pass  # the direction below finds the singularity and holds
        D_new, status, metrics = self._segment_direction(q_new, D)
        if status != MOVING:
            q_new = q_d
        new = self._anchor_vector(q_new, t, a[COUNT] + (status == MOVING), status, D_new, metrics)
        state.get_mutable_discrete_state(self._anchor).set_value(new)
        state.get_mutable_discrete_state(self._D).set_value(D_new.ravel(order="F"))
