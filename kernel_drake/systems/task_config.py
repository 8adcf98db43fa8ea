"""The `task` section of a scenario: a force task's phases, its force law and slide, checked
without building its feed source (`kernel_drake.systems.force_task`)."""

from dataclasses import dataclass, field

import numpy as np

from kernel_drake.config import scenario_choice, scenario_error, scenario_number, scenario_numbers
from kernel_drake.systems.contact_control_config import METHODS, CartesianControlConfig

MAX_PHASES = 100
MAX_FORCE_N = 1000.0
FORCE_LAWS = ("explicit", "adaptive")
MAX_SLIDE_M = 1.0
MAX_TANGENTIAL_GAIN_PER_S = 50.0  # K_i·T ≤ 0.5 at the 10 ms anchor period: a stable discrete integrator
MIN_TANGENT = 0.2  # the slide's direction at least ~11.5° off the tool axis


@dataclass
class ForcePhase:
    """One phase of the desired normal force: a ramp to `force_N` over `ramp_s`, then a hold."""

    force_N: float = 20.0
    ramp_s: float = 0.1
    hold_s: float = 0.5


@dataclass
class SlideConfig:
    """A straight tangential path while pressing: `distance_m` along `direction_W` (projected on the
    surface, across the tool axis) at `speed_m_per_s`, from `start_s` after the contact instant."""

    direction_W: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    distance_m: float = 0.0  # 0: no slide
    speed_m_per_s: float = 0.01
    start_s: float = 0.3
    ramp_s: float = 0.2  # the speed rises (and falls) at a constant acceleration over this time

    @property
    def enabled(self) -> bool:
        return self.distance_m > 0

    def validate(self) -> None:
        """Check the slide's fields; raises ScenarioError naming the field."""
        scenario_number("task.slide.distance_m", self.distance_m, non_negative=True)
        if not self.enabled:
            return
        if self.distance_m > MAX_SLIDE_M:
            raise scenario_error("task.slide.distance_m", f"more than {MAX_SLIDE_M:g} m")
        scenario_numbers("task.slide.direction_W", self.direction_W, length=3)
        if np.linalg.norm(self.direction_W) == 0:
            raise scenario_error("task.slide.direction_W", "a slide needs a direction (got the zero vector)")
        scenario_number("task.slide.speed_m_per_s", self.speed_m_per_s, positive=True)
        scenario_number("task.slide.start_s", self.start_s, non_negative=True)
        scenario_number("task.slide.ramp_s", self.ramp_s, non_negative=True)
        if self.ramp_s * self.speed_m_per_s > self.distance_m:
            raise scenario_error("task.slide.ramp_s", "longer than half the slide (ramp_s·speed > distance_m)")

    @property
    def duration_s(self) -> float:
        """The slide's duration (s): the distance at the speed, plus one ramp."""
        return self.distance_m / self.speed_m_per_s + self.ramp_s

    def advance_m(self, tau_s: float) -> float:
        """u(τ): the distance slid at τ after the contact instant (m): a constant acceleration over
        `ramp_s`, the speed, a constant deceleration over `ramp_s` to `distance_m`."""
        v, T_a, s = self.speed_m_per_s, self.ramp_s, tau_s - self.start_s
        end = self.duration_s
        if s <= 0:
            return 0.0
        if s >= end:
            return self.distance_m
        if T_a > 0 and s < T_a:
            return 0.5 * v * s * s / T_a
        if T_a > 0 and s > end - T_a:
            return self.distance_m - 0.5 * v * (end - s) ** 2 / T_a
        return v * (s - 0.5 * T_a)

    def tangent_W(self, axis_W) -> np.ndarray:
        """t_W: the direction projected across the tool axis a_W, unit; raises ScenarioError when it
        is (nearly) along the axis."""
        d = np.asarray(self.direction_W, float) / np.linalg.norm(self.direction_W)
        t = d - np.dot(d, axis_W) * np.asarray(axis_W)
        if np.linalg.norm(t) < MIN_TANGENT:
            raise scenario_error("task.slide.direction_W", f"{self.direction_W} is nearly along the tool axis "
                                 f"{np.round(axis_W, 4).tolist()} (the surface normal)")  # fmt: skip
        return t / np.linalg.norm(t)


@dataclass
class TaskConfig:
    """The force task (module docstring); off while `approach_speed_m_per_s` is 0."""

    approach_speed_m_per_s: float = 0.0
    # who presses: kernel (the paper's servo, the force loop in SF_p0), impedance or parallel (the
    # conventional Cartesian torque laws of kernel_drake.systems.contact_control, with `cartesian`'s gains)
    method: str = "kernel"
    cartesian: CartesianControlConfig = field(default_factory=CartesianControlConfig)
    contact_threshold_N: float = 1.0
    phases: list[ForcePhase] = field(default_factory=list)
    force_gain_m_per_s_per_N: float = 1e-3  # K_f of the explicit force law
    max_feed_m_per_s: float = 0.02
    # explicit: v̄ = K_f·(F_d − F_n); adaptive: the stiffness-normalized law with the profile's feedforward
    force_law: str = "explicit"
    correction_per_period: float = 0.3  # adaptive: γ, the fraction of the force error corrected per period
    stiffness_bounds_N_per_m: list[float] = field(default_factory=lambda: [1e3, 1e6])  # adaptive: k̂'s range
    # adaptive: between anchors, the feed stops for the rest of the period once the sensed force exceeds
    # the force the loop expects by this much (N; 0: off): a stiffer layer reached mid-period
    force_guard_N: float = 0.0
    # the force is lost (a breakthrough) when it falls below this fraction of the last anchor's; 0: never
    loss_fraction: float = 0.5
    # ... and stays below for this long (s; 0: at the first anchor below), the loop holding its feed meanwhile
    loss_persistence_s: float = 0.02
    # the loss rule is armed once the sensed force has reached this fraction of the first phase's force (0: at contact)
    loss_armed_fraction: float = 0.9
    # the scenario's pushes are known (a prescribed profile, input push_W): the loop takes their part out
    # of the sensed normal force, so that the contact's force tracks F_d (the sensor reads push + contact)
    known_push: bool = False
    # the sensor zeroed on the approach: the mean reading at the anchors of the run's first tare_s
    # (before contact) is taken off every reading the task uses, as an F/T sensor is biased before a task
    tare_s: float = 0.0
    # integral action on the tool point's tangential error (1/s; 0: off): the commanded path point is
    # shifted by K_i·∫e dt, e the measured tool point's offset from the path across the tool axis
    tangential_integral_gain_per_s: float = 0.0
    # the commanded rates start from rest: the approach speed and the kernel self-motion's rates rise
    # linearly over the run's first start_ramp_s (0: a step at t = 0, which the sensor reads as the
    # inertia of the bodies beyond it while the servo follows the step)
    start_ramp_s: float = 0.0
    # without a slide: the commanded tool point yields across the normal to the sensed contact force's
    # tangential part, v_t = K_t·f_t (m/s per N; 0: off), so that friction at a held tip does not build up
    # a load while the posture self-moves (the arm's deflection changes with the posture)
    tangential_relief_m_per_s_per_N: float = 0.0
    slide: SlideConfig = field(default_factory=SlideConfig)

    @property
    def enabled(self) -> bool:
        return self.approach_speed_m_per_s > 0

    def validate(self) -> None:
        """Check every field of the `task` section; raises ScenarioError naming the field."""
        scenario_number("task.approach_speed_m_per_s", self.approach_speed_m_per_s, non_negative=True)
        if not self.enabled:
            if self.phases:
                raise scenario_error("task.phases", "a force profile needs task.approach_speed_m_per_s > 0")
            return
        scenario_number("task.contact_threshold_N", self.contact_threshold_N, positive=True)
        scenario_number("task.force_gain_m_per_s_per_N", self.force_gain_m_per_s_per_N, positive=True)
        scenario_number("task.max_feed_m_per_s", self.max_feed_m_per_s, positive=True)
        if self.approach_speed_m_per_s > self.max_feed_m_per_s:
            raise scenario_error("task.approach_speed_m_per_s", "faster than task.max_feed_m_per_s")
        self._validate_law()
        scenario_choice("task.method", self.method, METHODS)
        self.cartesian.validate("task.cartesian")
        self.slide.validate()
        if not 1 <= len(self.phases) <= MAX_PHASES:
            raise scenario_error("task.phases", f"expected 1 to {MAX_PHASES} phases, got {len(self.phases)}")
        for i, phase in enumerate(self.phases):
            scenario_number(f"task.phases[{i}].force_N", phase.force_N, positive=True)
            if phase.force_N > MAX_FORCE_N:
                raise scenario_error(f"task.phases[{i}].force_N", f"more than {MAX_FORCE_N:g} N")
            scenario_number(f"task.phases[{i}].ramp_s", phase.ramp_s, non_negative=True)
            scenario_number(f"task.phases[{i}].hold_s", phase.hold_s, non_negative=True)

    def _validate_law(self) -> None:
        """The force law and its adaptive parameters."""
        scenario_choice("task.force_law", self.force_law, FORCE_LAWS)
        scenario_number("task.correction_per_period", self.correction_per_period, positive=True)
        if self.correction_per_period > 1:
            raise scenario_error("task.correction_per_period", "more than 1 (the whole error in one period)")
        scenario_numbers("task.stiffness_bounds_N_per_m", self.stiffness_bounds_N_per_m, length=2)
        low, high = self.stiffness_bounds_N_per_m
        if not 0 < low < high:
            raise scenario_error("task.stiffness_bounds_N_per_m", f"expected 0 < low < high, got {[low, high]}")
        scenario_number("task.loss_fraction", self.loss_fraction, non_negative=True)
        scenario_number("task.tare_s", self.tare_s, non_negative=True)
        scenario_number("task.start_ramp_s", self.start_ramp_s, non_negative=True)
        scenario_number("task.tangential_relief_m_per_s_per_N", self.tangential_relief_m_per_s_per_N,
                        non_negative=True)  # fmt: skip
        scenario_number("task.tangential_integral_gain_per_s", self.tangential_integral_gain_per_s, non_negative=True)
        if self.tangential_integral_gain_per_s > MAX_TANGENTIAL_GAIN_PER_S:
            raise scenario_error("task.tangential_integral_gain_per_s", f"more than {MAX_TANGENTIAL_GAIN_PER_S:g} 1/s")
        if self.tangential_integral_gain_per_s > 0 and self.tangential_relief_m_per_s_per_N > 0:
            raise scenario_error("task.tangential_integral_gain_per_s", "the tangential integral holds the path "
                                 "point, the relief (task.tangential_relief_m_per_s_per_N) yields it: one or the other")  # fmt: skip
        if self.loss_fraction >= 1:
            raise scenario_error("task.loss_fraction", f"expected a fraction below 1, got {self.loss_fraction:g}")
        scenario_number("task.loss_persistence_s", self.loss_persistence_s, non_negative=True)
        scenario_number("task.loss_armed_fraction", self.loss_armed_fraction, non_negative=True)
        if self.loss_armed_fraction > 1:
            raise scenario_error("task.loss_armed_fraction", f"expected a fraction up to 1, got "
                                 f"{self.loss_armed_fraction:g}")  # fmt: skip
        scenario_number("task.force_guard_N", self.force_guard_N, non_negative=True)
        if self.force_guard_N > 0 and self.force_law != "adaptive":
            raise scenario_error("task.force_guard_N", "the force guard needs task.force_law: adaptive")

    def start_factor(self, t_s: float) -> float:
        """The share (0 to 1) of the approach speed and the self-motion's rates commanded from t_s."""
        return 1.0 if self.start_ramp_s <= 0 else min(1.0, max(0.0, t_s) / self.start_ramp_s)

    def desired_force_N(self, tau_s: float) -> float:
        """F_d (N) at tau_s (s) after the contact instant (0 before it)."""
        if tau_s < 0:
            return 0.0
        previous, start = 0.0, 0.0
        for phase in self.phases:
            if tau_s < start + phase.ramp_s:
                return previous + (phase.force_N - previous) * (tau_s - start) / phase.ramp_s
            start += phase.ramp_s + phase.hold_s
            if tau_s < start:
                return phase.force_N
            previous = phase.force_N
        return previous

    def step_times_s(self) -> list[float]:
        """The start of each phase after the contact instant (s)."""
        times, start = [], 0.0
        for phase in self.phases:
            times.append(start)
            start += phase.ramp_s + phase.hold_s
        return times

    @staticmethod
    def commanded_depth_m(t_s: float) -> float:
        """No open-loop feed (`FeedProfile`'s hook): the task's feed is the force loop's output."""
        return 0.0
