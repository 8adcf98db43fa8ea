"""Feed along the tool axis without turning it: the paper's fibration SF_p0 as a drill feed.

`FeedTrajectorySource` is the kernel source (`kernel_drake.systems.kernel_source`) with a feed: at each
anchor q_a (time t_a), the segment's joint rate is

    q̇_a = D(q_a)·ω + G(q_a)·v̄,    G = B·(A·B)⁻¹·a_W,  B = SF_p0 at q_a (`sensibility.sf_p0`),

D·ω the SF_0 self-motion of the scenario's kernel law (it holds by the law's rules), G the joint
motion in SF_p0 (L·G = 0: no rotation; A·G = a_W: the tool point moves along the hole's axis a_W,
the tool's x axis at the start) and v̄ = (s(t_a + T) − s(t_a))/T the commanded feed's mean rate
over the segment, s(t) the commanded advance (`DrillingConfig.commanded_depth_m`: 0 until
`feed_start_s`, then `feed_m_per_s` up to the travel). With planned anchors the tool point is at
s(t_a) along the axis at every anchor, to first order; with online anchors the feed is an open-loop
rate (as a drill's feed is), added to the anchor the mode gives. Re-anchoring every T "updates A
and L" for both parts: the orientation drift of the feed (G computed at q_a, followed for T) falls
with T as the kernel drift does.

**The reference pose moves with the feed**: X_ref(t) = (R_ref, p_ref + s(t)·a_W). The pose
monitors, the pseudo-inverse baseline's task error and `Run.tool_position_m` use it
(`FeedProfile.reference`): the theoretical error of the feed source is its integration drift
against the commanded pose, as the kernel source's is against the fixed one.

`PseudoInverseFeedSource`: the conventional method with the same feed, q̇_d = J⁺(q_f)·([0; a_W·v̄]
− K_task·e(q_f, X_ref(t))) + (I − J⁺J)·q̇₀ every servo sample (`kernel_drake.systems.baselines`).
"""

import math
from dataclasses import dataclass

import numpy as np
from pydrake.math import RigidTransform

from kernel_drake.kinematics.force_aware import ForceAwareKernelLaw
from kernel_drake.kinematics.kernel_law import Anchor, HoldReason
from kernel_drake.kinematics.sensibility import SingularConfigurationError, sensibility
from kernel_drake.systems.baselines import PseudoInverseNullSpaceSource
from kernel_drake.systems.force_aware_source import ForceAwareRates
from kernel_drake.systems.kernel_source import AnchoredTrajectorySource, KernelTrajectorySource


@dataclass(frozen=True)
class FeedProfile:
    """The commanded feed: `depth_m(t)` along `axis_W` from the start pose `X_start`."""

    X_start: RigidTransform
    config: object  # a `kernel_drake.systems.drilling.DrillingConfig`

    @property
    def axis_W(self) -> np.ndarray:
        return self.X_start.rotation().col(0).copy()

    def depth_m(self, t_s: float) -> float:
        """The commanded depth (m) along `axis_W` at t_s (s)."""
        return self.config.commanded_depth_m(t_s)

    def mean_rate_m_per_s(self, t_s: float, period_s: float) -> float:
        """v̄ over [t_s, t_s + period_s]."""
        return (self.depth_m(t_s + period_s) - self.depth_m(t_s)) / period_s

    def reference(self, t_s: float) -> RigidTransform:
        """X_ref(t): the start pose advanced by the commanded depth along the axis."""
        return RigidTransform(self.X_start.rotation(), self.X_start.translation() + self.depth_m(t_s) * self.axis_W)

    def reference_positions_m(self, t_s) -> np.ndarray:
        """p_ref(t) for an array of times (rows, m, W)."""
        depths = np.array([self.depth_m(float(t)) for t in np.atleast_1d(t_s)])
        return self.X_start.translation() + depths[:, None] * self.axis_W


def feed_direction(arm, q, axis_W) -> np.ndarray:
    """G (n): the joint motion in SF_p0 at q that moves the tool point by a_W (unit, m/m) without
    turning the tool (L·G = 0, A·G = a_W). Raises SingularConfigurationError where A is not
    injective on SF_p0."""
    s = sensibility(arm, q)
    B = s.sf_p0
    AB = s.A @ B
    if B.shape[1] != 3 or np.linalg.svd(AB, compute_uv=False)[-1] < 1e-6:
        raise SingularConfigurationError("the tool point cannot move along its axis without turning (SF_p0 degenerate)")
    return B @ np.linalg.solve(AB, axis_W)


class FeedTrajectorySource(KernelTrajectorySource):
    """The kernel source with a feed along the tool axis (module docstring); the ports of
    `AnchoredTrajectorySource`. Needs `period_s` > 0 (the feed is re-linearized at every anchor)."""

    def __init__(self, law, *, q0, feed: FeedProfile, period_s: float, anchor: str = "planned",
                 integration: str = "euler"):  # fmt: skip
        self._feed, self._period = feed, period_s
        super().__init__(law, q0=q0, period_s=period_s, anchor=anchor, X_ref=feed.X_start, integration=integration)

    def _first_anchor(self, q0, status, D0, metrics) -> Anchor:
        return self._feed_anchor(q0, 0.0, 1, status, D0, metrics)

    @property
    def feed(self) -> FeedProfile:
        return self._feed

    def _feed_anchor(self, q_a, t_s, count, status, D, metrics, context=None) -> Anchor:
        """The anchor of a segment from q_a at t_s: self-motion D·ω (if the law moves) plus the feed
        (`context`: the anchor instant's; None for the first anchor, before any input)."""
        moving = status == HoldReason.MOVING
        qdot = D @ self._self_motion_rates(q_a, D, context) if moving else np.zeros(self._law.n)
        v = self._feed_rate_m_per_s(t_s, context)
        if v:
            qdot = qdot + v * feed_direction(self._arm, q_a, self._feed.axis_W)
        extra_W = self._extra_feed_W(q_a, t_s, context)
        if extra_W is not None:
            qdot = qdot + feed_direction(self._arm, q_a, extra_W)
        t_stop = self._law.time_to_limit(q_a, qdot) if qdot.any() else math.inf
        return Anchor(np.asarray(q_a, float), qdot, t_s, count, HoldReason(status), t_stop, *metrics)

    def _extra_feed_W(self, q_a, t_s: float, context):
        """A velocity of the tool point (m/s, W) added to the feed over the segment from t_s, moved
        in SF_p0 as the feed is (a force task's slide along the surface); None: none (the drill's)."""
        return None

    def _feed_rate_m_per_s(self, t_s: float, context) -> float:
        """v̄ of the segment from t_s (m/s): the commanded feed's mean rate (`context`: the anchor
        instant's, None for the first anchor; a force task's loop reads its inputs there)."""
        return self._feed.mean_rate_m_per_s(t_s, self._period)

    def _next_anchor(self, context):
        a, D = self.anchor(context), self.direction(context)
        t = context.get_time()
        if t <= a.t_s:
            return None  # anchored at this instant already
        if a.status in (HoldReason.SINGULAR, HoldReason.JOINT_LIMIT) and a.t_stop_s == 0.0:
            return None  # stopped for good (the two returns below): it stays so, with its reason
        q_d, _ = self.desired(context)
        metrics = (a.sigma_min, a.kernel_dimension)
        if t - a.t_s >= a.t_stop_s:  # stopped short of a joint limit: stay there
            return Anchor(q_d, np.zeros(self._n), t, a.count, HoldReason.JOINT_LIMIT, 0.0, *metrics), None
        q_new, D_new, status = q_d, D, a.status
        if a.status == HoldReason.MOVING:  # the self-motion goes on (a held one stays held; the feed goes on)
            q_new = self._anchor_configuration(context, q_d, D)
            D_new, status, metrics = self._segment_direction(q_new, D)
            if status != HoldReason.MOVING:
                q_new = q_d
        try:
            return self._feed_anchor(q_new, t, a.count + 1, status, D_new, metrics, context), D_new
        except SingularConfigurationError:
            return Anchor(q_d, np.zeros(self._n), t, a.count, HoldReason.SINGULAR, 0.0, *metrics), None


class ForceAwareFeedSource(ForceAwareRates, FeedTrajectorySource):
    """The feed with the force-aware law's self-motion (`kernel_drake.systems.force_aware_source`): the ports
    of `FeedTrajectorySource` plus the input `wrench_sensor` (6: torque N·m, force N, sensor frame S).
    Each segment's ω is `ForceAwareKernelLaw.rates` under the wrench measured at its anchor instant
    (the thrust included), about the tool point at the measured configuration; the first at rest."""

    def __init__(self, law: ForceAwareKernelLaw, **kwargs):
        self.check(law, kwargs)
        super().__init__(law, **kwargs)
        self._declare_wrench_input()

    def _self_motion_qdot(self, anchor) -> np.ndarray:
        """An anchor's joint rates without its feed part v̄·G (rad/s)."""
        v = self._feed.mean_rate_m_per_s(anchor.t_s, self._period)
        qdot = anchor.qdot_rad_per_s
        return qdot - v * feed_direction(self._arm, anchor.q_rad, self._feed.axis_W) if v else qdot


class PseudoInverseFeedSource(PseudoInverseNullSpaceSource):
    """The pseudo-inverse baseline with the feed and the moving reference (module docstring)."""

    def __init__(self, law, *, q0, feed: FeedProfile, period_s: float, task_gain_per_s: float,
                 feedback: str = "desired"):  # fmt: skip
        self._feed, self._step_s = feed, period_s
        super().__init__(law, q0=q0, period_s=period_s, task_gain_per_s=task_gain_per_s, feedback=feedback,
                         X_ref=feed.X_start)  # fmt: skip

    @property
    def feed(self) -> FeedProfile:
        return self._feed

    def _task(self, t_s: float):
        """The reference at the commanded depth and the feed's mean twist over the step from t_s."""
        v_W = self._feed.mean_rate_m_per_s(t_s, self._step_s) * self._feed.axis_W
        return self._feed.reference(t_s), np.concatenate([np.zeros(3), v_W])


def make_feed_source(scenario, law, *, q0, X_ref) -> AnchoredTrajectorySource:
    """The scenario's trajectory source with the drilling feed: the kernel source with a feed
    (kernel.method kernel; with the force-aware law if `law` is one) or the pseudo-inverse baseline with it."""
    k, feed = scenario.kernel, FeedProfile(X_ref, scenario.drilling)
    if k.method == "pseudoinverse":
        return PseudoInverseFeedSource(law, q0=q0, feed=feed, period_s=scenario.servo.period_s,
                                       task_gain_per_s=k.task_gain_per_s, feedback=k.feedback)  # fmt: skip
    kind = ForceAwareFeedSource if isinstance(law, ForceAwareKernelLaw) else FeedTrajectorySource
    return kind(law, q0=q0, feed=feed, period_s=k.period_s, anchor=k.anchor, integration=k.integration)
