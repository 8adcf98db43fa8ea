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
configurations with the reference tool pose X_ref (`kernel_drake.kinematics.manifold.correct_to_pose`), so
the self-motion has no integration drift however long it runs; q_d then jumps by the drift
removed (the docstring of kernel_drake.kinematics.manifold says what it costs and how it relates to the
pseudo-inverse the paper avoids).

Safety (a continuous plant ignores joint limits, so the desired trajectory must respect them):
every anchor applies the hold rule of `kernel_drake.kinematics.kernel_law` (singular, turning point,
velocity limit; once held, the source stays held) and each segment stops `limit_margin_rad`
short of the first joint position limit.

A numeric parameter switches the self-motion off and on (`KernelTrajectorySource.set_self_motion`,
the live command's switch): off, each new segment has rates zero, holding q_d still.

State (discrete, written only by the anchor update, a periodic unrestricted-update event that
is also declared as a forced one, so `CalcForcedUnrestrictedUpdate` takes one anchor by hand):
the anchor (`kernel_drake.kinematics.kernel_law.Anchor`, packed) and the direction D (n×m, column-major).
"""

import numpy as np
from pydrake.symbolic import MakeVectorVariable, Variable, if_then_else
from pydrake.symbolic import min as symbolic_min
from pydrake.systems.framework import BasicVector, LeafSystem
from pydrake.systems.primitives import SymbolicVectorSystem

from kernel_drake.kinematics.kernel_law import Anchor, HoldReason, LinearKernelLaw
from kernel_drake.kinematics.manifold import correct_to_pose, pseudo_inverse_step
from kernel_drake.kinematics.pose import error_vector_W
from kernel_drake.kinematics.sensibility import SingularConfigurationError, jacobian
from kernel_drake.systems.expressions import memoryless
from kernel_drake.systems.kernel_config import KernelConfig as KernelConfig

_T, _T_STOP = Anchor.T, Anchor.T_STOP


class AnchoredTrajectorySource(LeafSystem):
    """What the trajectory sources share: the law, the anchor and direction states, the input
    `q_measured` (n, rad) and the outputs `x_desired` (2n: q_d = q_a + min(t − t_a, t_stop)·q̇_a
    rad, q̇_d = q̇_a rad/s, 0 from t_stop on), `a_desired` (n, rad/s², zero), `kernel_direction`
    (n·m, D column-major) and `anchor` (`Anchor.size(n)`, the packed `Anchor`).

    Subclasses give the next anchor in `_next_anchor(context)`; the base declares the update event.
    """

    def __init__(self, law: LinearKernelLaw, anchor0: Anchor, D0: np.ndarray, *, update_period_s: float):
        super().__init__()
        self._law = law
        self._n, self._m = law.n, law.m
        self.update_period_s = update_period_s  # of the anchor update (0: none)
        n = self._n
        self._anchor = self.DeclareDiscreteState(anchor0.to_vector())
        self._D = self.DeclareDiscreteState(D0.ravel(order="F"))
        self._q_port = self.DeclareVectorInputPort("q_measured", n)
        state = {self.time_ticket(), self.xd_ticket()}
        self.DeclareVectorOutputPort("x_desired", 2 * n, self._calc_x_desired, prerequisites_of_calc=state)
        self.DeclareVectorOutputPort(
            "a_desired", n, lambda context, out: out.SetZero(), prerequisites_of_calc={self.nothing_ticket()}
        )
        self.DeclareStateOutputPort("kernel_direction", self._D)
        self.DeclareStateOutputPort("anchor", self._anchor)
        if update_period_s > 0:
            # Offset 0, like the servo's and the sensor's events, so that coinciding event times are
            # bit-identical and the integrator takes no extra sliver steps between them; the update
            # at t = 0 finds the start anchor there already and does nothing.
            self.DeclarePeriodicUnrestrictedUpdateEvent(
                period_sec=update_period_s, offset_sec=0.0, update=self._update_anchor
            )
        self.DeclareForcedUnrestrictedUpdateEvent(self._update_anchor)

    @property
    def law(self) -> LinearKernelLaw:
        return self._law

    def anchor(self, context) -> Anchor:
        """The current anchor."""
        return Anchor.from_vector(context.get_discrete_state(self._anchor).get_value(), self._n)

    def direction(self, context) -> np.ndarray:
        """The current direction D (n×m)."""
        return context.get_discrete_state(self._D).get_value().reshape((self._n, self._m), order="F")

    def desired(self, context):
        """(q_d, q̇_d) at the context's time."""
        value = np.empty(2 * self._n)
        self._write_desired(context, value)
        return value[: self._n], value[self._n :]

    def _write_desired(self, context, value) -> None:
        """value[:] = [q_d, q̇_d] at the context's time (runs at every servo sample)."""
        n = self._n
        a = context.get_discrete_state(self._anchor).get_value()
        elapsed = context.get_time() - a[2 * n + _T]
        t_stop = a[2 * n + _T_STOP]
        if elapsed >= t_stop:
            value[:n] = a[:n] + t_stop * a[n : 2 * n]
            value[n:] = 0.0
        else:
            value[:n] = a[:n] + elapsed * a[n : 2 * n]
            value[n:] = a[n : 2 * n]

    def _calc_x_desired(self, context, output: BasicVector):
        self._write_desired(context, output.get_mutable_value())

    def desired_state_system(self) -> SymbolicVectorSystem:
        """`x_desired` as a C++ system of the time and this source's `anchor` output (connect it to
        the system's input): the same formula as `_write_desired`, the same values bit for bit
        (`tests/test_performance.py`), and no Python at each evaluation (the servo's samples)."""
        n = self._n
        a, t = MakeVectorVariable(Anchor.size(n), "anchor"), Variable("t")
        elapsed, t_stop = t - a[2 * n + _T], a[2 * n + _T_STOP]
        moving = symbolic_min(elapsed, t_stop)
        q_d = [a[i] + moving * a[n + i] for i in range(n)]
        qdot_d = [if_then_else(elapsed >= t_stop, 0.0, a[n + i]) for i in range(n)]
        return memoryless(a, q_d + qdot_d, time=t)

    def _update_anchor(self, context, state):
        """The anchor update: write the next anchor (and its direction), if any."""
        update = self._next_anchor(context)
        if update is not None:
            anchor, D = update
            state.get_mutable_discrete_state(self._anchor).set_value(anchor.to_vector())
            if D is not None:
                state.get_mutable_discrete_state(self._D).set_value(D.ravel(order="F"))

    def _next_anchor(self, context) -> tuple[Anchor, np.ndarray | None] | None:
        raise NotImplementedError


def _start_error(law: LinearKernelLaw, metrics) -> str:
    """Why the kernel law cannot start: a singular Jacobian, or independent joints that do not
    parametrise its kernel (its rank is fine, the dependent joints' block is singular)."""
    sigma, dimension = metrics
    if sigma >= law.min_singular_value and dimension == law.n - 6:
        names = ", ".join(law.arm.joint_names[j] for j in law.independent)
        return (f"the independent joints (kernel.independent_joints: {names}) cannot parametrise the kernel at this "
                "start configuration: choose others, or another start")  # fmt: skip
    return f"singular start configuration (smallest singular value of the Jacobian {sigma:.3g}, kernel dimension {dimension})"


class KernelTrajectorySource(AnchoredTrajectorySource):
    """The paper's kernel trajectories; ports of `AnchoredTrajectorySource` (`q_measured` is read
    by measured and projected anchors and by pose feedback only)."""

    def __init__(
        self,
        law: LinearKernelLaw,
        *,
        q0,
        period_s: float = 0.0,
        anchor: str = "planned",
        manifold_iterations: int = 0,
        X_ref=None,
        integration: str = "euler",
        pose_feedback_gain_per_s: float = 0.0,
    ):
        """`law`: the kernel law (arm, independent joints, rates, hold thresholds); `q0`: the start
        (rad); `period_s`: re-anchoring period (0: one kernel trajectory); the options of the
        module docstring; `X_ref`: the reference tool pose (default: at q0)."""
        arm = law.arm
        self._mode = anchor
        self._iterations = manifold_iterations
        self._midpoint_step_s = period_s if integration == "midpoint" and period_s > 0 else 0.0
        self._pose_feedback = pose_feedback_gain_per_s * period_s  # per-anchor fraction of the correction
        self._X_ref = X_ref if X_ref is not None else arm.tool_pose(q0)
        self._arm, self._law = arm, law
        q0 = np.asarray(q0, float)
        D0, status, metrics = self._segment_direction(q0, None)
        if status == HoldReason.SINGULAR:
            raise SingularConfigurationError(_start_error(law, metrics))
        super().__init__(law, self._first_anchor(q0, status, D0, metrics), D0, update_period_s=period_s)
        self._self_motion_on = self.DeclareNumericParameter(BasicVector([1.0]))

    def self_motion_on(self, context) -> bool:
        """Whether the self-motion runs (the numeric parameter `set_self_motion` writes; on by default)."""
        return bool(context.get_numeric_parameter(self._self_motion_on).GetAtIndex(0))

    def set_self_motion(self, context, on: bool) -> None:
        """Switch the self-motion on or off in `context` (this source's) and take an anchor at once:
        off, the new segment holds still at q_d (its rates zero, not a hold: it can resume); on, it
        moves along the kernel again at the law's rates. Between simulator steps (a live run)."""
        context.get_mutable_numeric_parameter(self._self_motion_on).SetAtIndex(0, 1.0 if on else 0.0)
        scratch = self.CreateDefaultContext()  # the update's output: the current state, then the new anchor
        scratch.SetStateAndParametersFrom(context)
        self.CalcForcedUnrestrictedUpdate(context, scratch.get_mutable_state())
        context.get_mutable_discrete_state().SetFrom(scratch.get_discrete_state())

    def _first_anchor(self, q0, status, D0, metrics) -> Anchor:
        """The anchor at t = 0 from q0 along D0 (before any input)."""
        return self._law.anchor(q0, 0.0, 1, status, D0, metrics, self._self_motion_rates(q0, D0, None))

    def _self_motion_rates(self, q_a, D, context) -> np.ndarray:
        """ω (rad/s, per independent joint) of a moving segment from q_a along D, `context` the anchor
        instant's (None for the first anchor): the law's constant rates."""
        return self._law.omega

    def _segment_direction(self, q, D_previous):
        """The direction of the segment that starts at q: the kernel direction at q (Euler, the
        paper's rule) or, with `integration="midpoint"`, at the segment's predicted midpoint."""
        law = self._law
        D, status, metrics = law.direction(q, D_previous)
        if self._midpoint_step_s and status == HoldReason.MOVING:
            # Only the direction at the midpoint (its σ_min and limits were just checked nearby).
            try:
                D_mid = law.solve(jacobian(self._arm, q + 0.5 * self._midpoint_step_s * (D @ law.omega)))
            except SingularConfigurationError:
                return D, status, metrics
            if law.within_velocity_limits(D_mid) and float((D_mid * D).sum()) > 0:
                D = D_mid
        return D, status, metrics

    def _anchor_configuration(self, context, q_d, D):
        """The new anchor's configuration: q_d (planned), q_measured (measured) or q_d plus the
        deflection's projection on span(D) = SF_0 (projected); then the optional corrections."""
        q_new = q_d
        if self._mode == "measured":
            q_new = np.array(self._q_port.Eval(context))
        elif self._mode == "projected":
            deflection = self._q_port.Eval(context) - q_d
            q_new = q_d + D @ np.linalg.solve(D.T @ D, D.T @ deflection)
        try:
            if self._iterations:
                q_new, _ = correct_to_pose(self._arm, q_new, self._X_ref, iterations=self._iterations)
            if self._pose_feedback:
                q_m = np.array(self._q_port.Eval(context))
                e_m = error_vector_W(self._X_ref, self._arm.tool_pose(q_m))
                q_new = q_new - self._pose_feedback * pseudo_inverse_step(jacobian(self._arm, q_m), e_m)
        except SingularConfigurationError:
            pass  # the direction at q_new finds the singularity and holds
        return q_new

    def _next_anchor(self, context):
        a, D = self.anchor(context), self.direction(context)
        t = context.get_time()
        if a.status != HoldReason.MOVING or t <= a.t_s:
            return None  # held (stay at the hold configuration), or anchored at this instant already
        q_d, _ = self.desired(context)
        if t - a.t_s >= a.t_stop_s:
            metrics = (a.sigma_min, a.kernel_dimension)
            return self._law.anchor(q_d, t, a.count, HoldReason.JOINT_LIMIT, D, metrics), None
        q_new = self._anchor_configuration(context, q_d, D)
        D_new, status, metrics = self._segment_direction(q_new, D)
        if status != HoldReason.MOVING:
            q_new = q_d
        omega = self._self_motion_rates(q_new, D_new, context) if status == HoldReason.MOVING else None
        if omega is not None and not self.self_motion_on(context):
            omega = np.zeros(self._law.m)  # switched off: a still segment at q_d
        return self._law.anchor(q_new, t, a.count + (status == HoldReason.MOVING), status, D_new, metrics, omega), D_new
