"""A force task: approach a surface along the tool axis, then press it with a desired normal force.

A scenario's `task:` section (off while `approach_speed_m_per_s` is 0; with a `contact:` world) runs
the paper's method with a force loop: the kernel source keeps its SF_0 self-motion (the scenario's
kernel law) and moves the tool along its axis a_W (the tool's x axis at the start) without turning
it, through SF_p0 — the drill's feed of `kernel_drake.systems.feed_source` — with the feed rate the
force loop's output. At each anchor t_k (every `kernel.period_s`) the source reads the sensor:

* the normal force F_n = −a_W · f_W (N; f_W the sensor's force on the tool, in W: the surface
  pushes back along −a_W);
* *approach* until F_n ≥ `contact_threshold_N` (the contact instant t_c, state): v̄ = the approach speed;
* *press*: the explicit (integral) force law v̄ = K_f·(F_d(t_k − t_c) − F_n), clamped to
  ±`max_feed_m_per_s`: the commanded normal position s(t) in SF_p0 moves until the sensed force
  is the desired one. F_d is the `phases` profile from t_c: each phase ramps from the previous
  force (0 at t_c) to its `force_N` over `ramp_s` (0: a step), then holds it for `hold_s`; the
  last force holds after the last phase.

The loop's gain: with a contact of stiffness k (surface and arm in series) the force error falls by
the factor 1 − K_f·k·T per anchor period T, so K_f·k·T of about 0.2 settles in ~20 periods.
On a ramp the explicit law lags by Ḟ_d/(K_f·k), and one K_f cannot suit a soft and a hard layer
alike. `force_law: adaptive` normalizes by the stiffness it measures: the secant
k̂ = ΔF_n/Δs over each anchor period that moved the tool (≥ 0.5 µm, a positive sample, clamped to
`stiffness_bounds_N_per_m`, filtered by ½; k̂ starts at the upper bound), and the feed moves by

    Δs = (F_d(τ + T) − F_d(τ) + γ·(F_d(τ) − F_n)) / k̂,    v̄ = Δs/T,

the profile's own increase (feedforward) plus the fraction γ (`correction_per_period`) of the error.

*A force guard* (`force_guard_N` > 0, the adaptive law): the loop reads the force at its anchors, and a
stiffer layer reached within a period builds its force there (the contact's k₂·(τ·v̄ + depth past
the layer), N) before the next anchor reads it. The guard reads the sensor between anchors (every
`GUARD_PERIOD_S`): once the sensed force exceeds the desired by `force_guard_N` while the feed
advances, the segment goes on from its commanded point without the feed for the rest of the period
(its self-motion and tangential part unchanged); the loop takes the feed's advance up to then as the
period's step (k̂'s secant sees the stiffer layer at the next anchor).

*A known push* (`known_push`, with the scenario's `pushes`): a push on the links beyond the sensor is
read with the contact, F_n = F_contact − a_W·f_push; the loop (and a Cartesian controller) adds
a_W·f_push back, f_push the prescribed push force in W (input `push_W`), and so regulates the contact's
force. Without it the loop regulates the sum: the contact force falls short by the push's normal part.

*A tare* (`tare_s` > 0): the mean of the readings at the anchors within the run's first `tare_s`
(before contact, the tool on its approach) is taken off every reading the task uses (the loop, the
force-aware law, a Cartesian controller; output `task`), as an F/T sensor is biased before a task:
a bias the sensor's gravity tare leaves (the model's masses beyond the sensor, a payload) goes.

*A start from rest* (`start_ramp_s` > 0): the approach speed and the kernel self-motion's rates (the
linear law's) are the ramp's share min(1, t_a/start_ramp_s) at each anchor t_a: a step of the
commanded rates at t = 0 makes the servo accelerate the bodies beyond the sensor, which reads their
inertia (on the Panda up to ~5 N, above the contact threshold, with the tool in the air).

*Loss of force* (a breakthrough, `kernel_drake.systems.contact.Breakaway`): once pressing, when the
sensed force falls below `loss_fraction` of the last anchor's before the drop (that one at least twice
the contact threshold) and of the desired, and stays below for `loss_persistence_s`, the loop stops
feeding for good (v̄ = 0; the kernel self-motion goes on); while the drop lasts less it holds the feed
(v̄ = 0) and takes up the force law again if the force comes back. The rule is armed only once the sensed
force has reached `loss_armed_fraction` of the first phase's force: the bounce of the first impact
(the tool lifting off the surface for a few ms while the desired force still ramps) is no breakthrough.

*Who presses* (`method`): ``kernel``, the above; ``impedance`` or ``parallel``, a conventional
Cartesian torque law in place of the servo (`kernel_drake.systems.contact_control`), which reads the
`task` output (t_c, F_d, the loss instant, the tare): the source approaches as above, then holds its set-point
(v̄ = 0) and the controller presses; the self-motion does not run (the builder gives the law no rate).
With the force-aware kernel law (`kernel.law: force_aware`) the source is `ForceAwareTaskSource`:
the kernel self-motion redistributes the joint torques under the sensed wrench while the loop presses.
"""

import numpy as np

from kernel_drake.config import scenario_error
from kernel_drake.kinematics.force_aware import tool_wrench_W
from kernel_drake.kinematics.kernel_law import Anchor
from kernel_drake.systems.feed_source import FeedProfile, FeedTrajectorySource, feed_direction
from kernel_drake.systems.force_aware_source import ForceAwareRates
from kernel_drake.systems.task_config import MAX_FORCE_N as MAX_FORCE_N
from kernel_drake.systems.task_config import ForcePhase as ForcePhase
from kernel_drake.systems.task_config import TaskConfig

MIN_ESTIMATE_STEP_M = 5e-7  # a stiffness sample needs the tool to have moved this far in a period
STIFFNESS_FILTER = 0.5  # k̂ ← k̂ + STIFFNESS_FILTER·(sample − k̂)
# the loop's state: the contact instant (s, −1 before), the force and the feed rate at the last anchor, k̂,
# the instant the force was lost (s, −1 while it holds), the sum of the readings for the tare (6, S) and their count,
# the instant a drop began (s, −1: none pending), the force at the anchor before it (N), the loss rule armed (0/1),
# the tangential relief's velocity of the current segment (3, m/s, W), the tangential integral's offset of the path
# point (3, m, W)
T_C, F_PREVIOUS, V_PREVIOUS, K_HAT, T_LOST = range(5)
TARE, TARE_COUNT = slice(5, 11), 11
T_DROP, F_BEFORE_DROP, ARMED = 12, 13, 14
RELIEF = slice(15, 18)
OFFSET = slice(18, 21)
TRIPPED = 21  # the force guard stopped the feed since the last anchor (0/1)
STATE_SIZE = 22
GUARD_PERIOD_S = 1e-3  # the force guard reads the sensor at its rate (1 kHz)
MAX_OFFSET_M = 2e-3  # the tangential integral's offset is clamped to this length (anti-windup)


def normal_force_N(arm, q_rad, wrench_S, axis_W) -> float:
    """F_n = −a_W·f_W (N): the sensed force on the tool against the axis (a surface pushing back)."""
    return -float(np.dot(axis_W, tool_wrench_W(arm, q_rad, wrench_S)[3:]))


class ForceTaskFeedSource(FeedTrajectorySource):
    """The feed source whose feed rate is the force loop's (module docstring): the ports of
    `FeedTrajectorySource` plus the input `wrench_sensor` (6: torque N·m, force N, in S) and the
    output `task` (9: the contact instant t_c, s, −1 before contact; the desired force F_d, N; the
    instant the force was lost or a drop began, s, −1 while it holds (a bounce's drop returns to −1); the tare, 6 in S, zeros without `tare_s`)."""

    def __init__(self, law, *, q0, X_ref, task: TaskConfig, period_s: float, anchor: str = "planned",
                 integration: str = "euler"):  # fmt: skip
        if law.arm.sensor_frame is None:
            raise ValueError(f"{law.arm.model_path.name}: a force task reads the 'ft_sensor' weld")
        self._task = task
        axis_W = X_ref.rotation().col(0).copy()
        self._tangent_W = task.slide.tangent_W(axis_W) if task.slide.enabled else np.zeros(3)
        super().__init__(law, q0=q0, feed=FeedProfile(X_ref, task), period_s=period_s, anchor=anchor,
                         integration=integration)  # fmt: skip
        self._wrench_port = self.DeclareVectorInputPort("wrench_sensor", 6)
        self._push_port = self.DeclareVectorInputPort("push_W", 3) if task.known_push else None
        initial = np.zeros(STATE_SIZE)
        initial[T_C], initial[K_HAT], initial[T_LOST] = -1.0, task.stiffness_bounds_N_per_m[1], -1.0
        initial[T_DROP] = -1.0
        self._contact = self.DeclareDiscreteState(initial)
        self.DeclareVectorOutputPort("task", 9, self._calc_task, prerequisites_of_calc={self.all_state_ticket()})
        if task.force_guard_N > 0:
            self.DeclarePeriodicUnrestrictedUpdateEvent(period_sec=GUARD_PERIOD_S, offset_sec=0.0, update=self._guard)

    @staticmethod
    def tare_S(state) -> np.ndarray:
        """The tare (6, S: torque N·m, force N) of a loop state: the mean of its readings (zeros before any)."""
        count = state[TARE_COUNT]
        return state[TARE] / count if count > 0 else np.zeros(6)

    def reading_S(self, context, state=None) -> np.ndarray:
        """The sensor's reading less the tare (6, S), as the task uses it."""
        if state is None:
            state = context.get_discrete_state(self._contact).get_value()
        return self._wrench_port.Eval(context) - self.tare_S(state)

    def _loop(self, context) -> tuple[float, np.ndarray]:
        """(v̄ m/s, the loop's next state) at the context's instant, from the sensed force and the state."""
        task, t = self._task, context.get_time()
        state = context.get_discrete_state(self._contact).get_value().copy()
        state[OFFSET] = self._tangential_offset_W(context, state)  # from the state before this anchor, as the feed's
        F_n = self._sensed_normal_N(context, state)
        self._secant_stiffness(state, F_n)
        if state[T_C] < 0 and F_n >= task.contact_threshold_N:
            state[T_C] = t
        if state[T_C] < 0 and t <= task.tare_s:  # a reading for the tare, at rest on the approach
            state[TARE] += self._wrench_port.Eval(context)
            state[TARE_COUNT] += 1
        dropping = self._update_loss(state, t, F_n, task.desired_force_N(t - state[T_C]))
        if state[T_LOST] >= 0 or dropping:
            v = 0.0  # the surface gave way: stop feeding (for good once the drop has lasted)
        elif state[T_C] < 0:
            v = task.approach_speed_m_per_s * task.start_factor(t)
        elif task.method != "kernel":
            v = 0.0  # a Cartesian controller presses (kernel_drake.systems.contact_control): the set-point stays
        else:
            v = self._press_rate_m_per_s(t - state[T_C], F_n, state[K_HAT])
        v = float(np.clip(v, -task.max_feed_m_per_s, task.max_feed_m_per_s))
        state[F_PREVIOUS], state[V_PREVIOUS], state[TRIPPED] = F_n, v, 0.0
        state[RELIEF] = self._relief_W(context, state)
        return v, state

    def _guard(self, context, state) -> None:
        """The force guard between anchors (`force_guard_N`): once the sensed force exceeds the desired
        by `force_guard_N` while the feed advances, the segment goes on from its commanded point without
        the feed (its self-motion and tangential part unchanged), and the loop takes the feed's advance up
        to then as the period's step."""
        loop = context.get_discrete_state(self._contact).get_value()
        a, t = self.anchor(context), context.get_time()
        v, elapsed = loop[V_PREVIOUS], t - a.t_s
        if loop[T_C] < 0 or loop[TRIPPED] or v <= 0 or not 1e-9 < elapsed < self._period - 1e-9:
            return
        F_n = self._sensed_normal_N(context, loop)
        if F_n - self._task.desired_force_N(t - loop[T_C]) <= self._task.force_guard_N:
            return
        q_d, _ = self.desired(context)
        qdot = a.qdot_rad_per_s - v * feed_direction(self._arm, a.q_rad, self._feed.axis_W)
        t_stop = self._law.time_to_limit(q_d, qdot) if qdot.any() else np.inf
        anchor = Anchor(q_d, qdot, t, a.count, a.status, t_stop, a.sigma_min, a.kernel_dimension)
        state.get_mutable_discrete_state(self._anchor).set_value(anchor.to_vector())
        loop = loop.copy()
        loop[V_PREVIOUS], loop[TRIPPED] = v * elapsed / self._period, 1.0
        state.get_mutable_discrete_state(self._contact).set_value(loop)

    def _sensed_normal_N(self, context, state) -> float:
        """F_n (N): the sensed force along the approach direction a_W at the context's instant (`state`
        the loop's, for the tare), with the known push's part of the reading (−a_W·f_push) taken out."""
        F_n = normal_force_N(self._arm, self._q_port.Eval(context), self.reading_S(context, state),
                             self._feed.axis_W)  # fmt: skip
        if self._push_port is not None:
            F_n += float(self._feed.axis_W @ self._push_port.Eval(context))
        return F_n

    def _secant_stiffness(self, state, F_n: float) -> None:
        """k̂ in `state` from the secant over the last period (module docstring), filtered by ½."""
        step_m = state[V_PREVIOUS] * self._period
        if abs(step_m) >= MIN_ESTIMATE_STEP_M and (F_n - state[F_PREVIOUS]) / step_m > 0:
            sample = np.clip((F_n - state[F_PREVIOUS]) / step_m, *self._task.stiffness_bounds_N_per_m)
            state[K_HAT] += STIFFNESS_FILTER * (sample - state[K_HAT])

    def _relief_W(self, context, state) -> np.ndarray:
        """The tangential relief's velocity (m/s, W) from the reading at the context's instant: K_t times
        the sensed contact force's part across a_W, once pressing (zeros before, after a loss, without it)."""
        K_t = self._task.tangential_relief_m_per_s_per_N
        if K_t <= 0 or state[T_C] < 0 or state[T_LOST] >= 0:
            return np.zeros(3)
        f_W = tool_wrench_W(self._arm, self._q_port.Eval(context), self.reading_S(context, state))[3:]
        if self._push_port is not None:  # the known push's part of the reading
            f_W = f_W - self._push_port.Eval(context)
        a_W = self._feed.axis_W
        return K_t * (f_W - np.dot(f_W, a_W) * a_W)

    def _loop_contact_instant(self, context, state) -> None:
        """T_C in `state` as the loop sets it at the context's instant (the threshold crossed now)."""
        if state[T_C] < 0 and self._sensed_normal_N(context, state) >= self._task.contact_threshold_N:
            state[T_C] = context.get_time()

    def _update_loss(self, state, t: float, F_n: float, F_d: float) -> bool:
        """The loss rule at this anchor (module docstring), in `state`: arms it, starts, ends or confirms
        a drop (T_LOST = its start once it has lasted `loss_persistence_s`); True while a drop is pending."""
        task = self._task
        if task.loss_fraction <= 0 or state[T_C] < 0 or state[T_LOST] >= 0:
            return False
        if F_n >= task.loss_armed_fraction * task.phases[0].force_N:
            state[ARMED] = 1.0
        if state[T_DROP] < 0:  # no drop pending: one starts when the force falls below the last anchor's share
            if not (state[ARMED] and state[F_PREVIOUS] >= 2 * task.contact_threshold_N
                    and F_n < task.loss_fraction * min(state[F_PREVIOUS], F_d)):  # fmt: skip
                return False
            state[T_DROP], state[F_BEFORE_DROP] = t, state[F_PREVIOUS]
        if F_n >= task.loss_fraction * min(state[F_BEFORE_DROP], F_d):  # the force came back: a bounce
            state[T_DROP] = -1.0
            return False
        if t - state[T_DROP] >= task.loss_persistence_s - 1e-9:
            state[T_LOST] = state[T_DROP]  # the loss dates from the drop's start
        return state[T_LOST] < 0

    def _press_rate_m_per_s(self, tau_s: float, F_n: float, k_hat: float) -> float:
        """v̄ of the force law (module docstring) at tau_s after the contact instant."""
        task, F_d = self._task, self._task.desired_force_N(tau_s)
        if task.force_law == "explicit":
            return task.force_gain_m_per_s_per_N * (F_d - F_n)
        feedforward_N = task.desired_force_N(tau_s + self._period) - F_d
        return (feedforward_N + task.correction_per_period * (F_d - F_n)) / (k_hat * self._period)

    def _tangential_offset_W(self, context, state) -> np.ndarray:
        """The tangential integral's offset after this anchor (m, W; `state` the loop's before it): the
        last one plus K_i·T·e, e the path point less the measured tool point (q_measured through the
        model) across a_W, clamped to `MAX_OFFSET_M`, while the tool is in the air (the approach, after a
        loss of force) or slides; held while it presses at a point (static friction holds the tip there: an integral
        would wind up against it and tilt the tool); zeros with the integral off."""
        gain, slide, t_c = self._task.tangential_integral_gain_per_s, self._task.slide, state[T_C]
        if gain <= 0:
            return np.zeros(3)
        sliding = slide.enabled and t_c >= 0 and 0 <= context.get_time() - t_c - slide.start_s <= slide.duration_s
        if t_c >= 0 and state[T_LOST] < 0 and not sliding:  # pressing at a point: friction holds the tip there
            return state[OFFSET].copy()
        a_W = self._feed.axis_W
        p_W = self._arm.tool_pose(self._q_port.Eval(context)).translation()
        error_W = self.path_point_W(context.get_time(), t_c) - p_W
        offset_W = state[OFFSET] + gain * self._period * (error_W - np.dot(error_W, a_W) * a_W)
        length = np.linalg.norm(offset_W)
        return offset_W * (MAX_OFFSET_M / length) if length > MAX_OFFSET_M else offset_W

    def _extra_feed_W(self, q_a, t_s: float, context, offset_W=None):
        """With a slide or the tangential integral: the tangential velocity that takes the anchor's tool
        point (q_a through the model) to the path's point at the segment's end, u(τ + T)·t_W from the
        start point (plus the integral's offset: `offset_W`, or the one after this anchor), within the
        plane across a_W (it also holds the start point before the slide). Without either, with
        `tangential_relief_m_per_s_per_N`: the relief's velocity at this anchor (`_relief_W`)."""
        slide, task = self._task.slide, self._task
        if context is None:
            return None
        if not (slide.enabled or task.tangential_integral_gain_per_s > 0):
            if task.tangential_relief_m_per_s_per_N <= 0:
                return None
            state = context.get_discrete_state(self._contact).get_value().copy()
            self._loop_contact_instant(context, state)
            return self._relief_W(context, state)
        state = context.get_discrete_state(self._contact).get_value()
        t_c = state[T_C]
        u_m = slide.advance_m(t_s + self._period - t_c) if t_c >= 0 and slide.enabled else 0.0
        if offset_W is None:
            offset_W = self._tangential_offset_W(context, state)
        target_W = self._feed.X_start.translation() + u_m * self._tangent_W + offset_W
        gap_W = target_W - self._arm.tool_pose(q_a).translation()
        a_W = self._feed.axis_W
        return (gap_W - np.dot(gap_W, a_W) * a_W) / self._period

    def path_point_W(self, t_s: float, t_c: float) -> np.ndarray:
        """The slide's commanded point in the surface plane at t_s (the start point plus u·t_W)."""
        u_m = self._task.slide.advance_m(t_s - t_c) if t_c >= 0 and self._task.slide.enabled else 0.0
        return self._feed.X_start.translation() + u_m * self._tangent_W

    def _feed_rate_m_per_s(self, t_s: float, context) -> float:
        if context is None:
            return self._task.approach_speed_m_per_s * self._task.start_factor(t_s)
        return self._loop(context)[0]

    def _self_motion_rates(self, q_a, D, context) -> np.ndarray:
        """The law's rates, times the start ramp's share at the anchor instant (`task.start_ramp_s`)."""
        t_s = 0.0 if context is None else context.get_time()
        return super()._self_motion_rates(q_a, D, context) * self._task.start_factor(t_s)

    def _update_anchor(self, context, state):
        """The anchor update, and the contact instant once the threshold is crossed."""
        loop = self._loop(context)[1]
        super()._update_anchor(context, state)
        state.get_mutable_discrete_state(self._contact).set_value(loop)

    def _calc_task(self, context, output) -> None:
        state = context.get_discrete_state(self._contact).get_value()
        t_c = state[T_C]
        desired = self._task.desired_force_N(context.get_time() - t_c) if t_c >= 0 else 0.0
        lost = state[T_LOST] if state[T_LOST] >= 0 else state[T_DROP]  # pending too: a controller stops pressing
        output.SetFromVector(np.concatenate([[t_c, desired, lost], self.tare_S(state)]))


class ForceAwareTaskSource(ForceAwareRates, ForceTaskFeedSource):
    """The force task with the force-aware law's self-motion (`kernel_drake.systems.force_aware_source`):
    the ports of `ForceTaskFeedSource`; each segment's ω is `ForceAwareKernelLaw.rates` under the
    wrench sensed at its anchor instant, within the rate change of the current segment's ω."""

    def __init__(self, law, **kwargs):
        self.check(law, kwargs)
        # its segment's ω is the anchor's rates less the whole period's feed, which the guard takes out
        if kwargs["task"].force_guard_N > 0:
            raise scenario_error("task.force_guard_N", "the force guard is not for kernel.law: force_aware")
        super().__init__(law, **kwargs)  # declares the input `wrench_sensor` the law reads

    def _self_motion_rates(self, q_a, D, context) -> np.ndarray:
        """ω of the segment from q_a (rad/s); at rest for the first anchor (`context` None). The
        current segment's ω: its joint rates less the loop's feed and the slide (as `_feed_anchor`
        added them at its anchor)."""
        if context is None:
            return np.zeros(self._law.m)
        a = self.anchor(context)
        state = context.get_discrete_state(self._contact).get_value()
        qdot = a.qdot_rad_per_s - state[V_PREVIOUS] * feed_direction(self._arm, a.q_rad, self._feed.axis_W)
        task = self._task
        if task.slide.enabled or task.tangential_integral_gain_per_s > 0:
            extra_W = self._extra_feed_W(a.q_rad, a.t_s, context, offset_W=state[OFFSET])
        else:
            extra_W = state[RELIEF]
        if extra_W is not None and np.any(extra_W):
            qdot = qdot - feed_direction(self._arm, a.q_rad, extra_W)
        previous = qdot[self._law.independent]
        return self._law.rates(q_a, D, self.tool_wrench(context), self.update_period_s, previous)

    def tool_wrench(self, context) -> np.ndarray:
        """F_T (about the tool point, in W) from the reading less the tare."""
        return tool_wrench_W(self._law.arm, self._q_port.Eval(context), self.reading_S(context))
