"""The planned kernel law (ours, beyond the paper): self-motion along the widest path to where to stand.

Where the force-aware law (`kernel_drake.kinematics.force_aware`) climbs the torque margin from
the current posture and stops on the first local maximum, this law plans: from the sensed push
F·d it takes the best reachable posture of the sampled self-motion through q0 and the widest
path to it (`kernel_drake.kinematics.reach`: every posture on the path holds the push × `margin`)
and moves the independent joints along that path, the tool held by the servo and, at every
anchor, the manifold correction (`kernel.manifold_iterations`).

**The sensed push.** At each anchor (every `kernel.period_s`) the sensor's wrench, converted to
the tool point in W at the measured configuration (`force_aware.tool_wrench_W`), is low-passed,

    f ← f + α·(f_measured − f),   α = period / (`filter_time_constant_s` + period),

and its force part f (N, W) is the push. Below `min_force_N` there is no push to plan for and the
law holds still.

**When it plans.** A plan (start sample, direction, magnitude) is kept until the filtered push
turns by more than `replan_angle_rad` from its direction or grows beyond `replan_force_ratio` ×
its magnitude (the margin on the path was checked for that magnitude); the new plan starts at the
sample nearest the current anchor. A path keeps clear of the joint limits: the samples whose
clearance (`reach.ManifoldTerms.clearance_rad`: the room to the nearest limit less the largest
joint change to a neighbour) is below the source's stop margin `kernel.limit_margin_rad` are
left out of every plan, so the motion between samples does not stop short of a limit. Every
posture on a path holds at least `keep_ratio` × the start's limit (default 1): the law never
passes a posture weaker than where it stands, so a push that keeps growing while it moves finds it
no weaker than holding still would. A plan whose target does not beat its start by more than
`min_gain` is standing still.

**The timed rule** (`rule: timed`, `reach.plan_timed_path`). In place of the keep rule a posture
on a path may be weaker than the start if the push, growing at its sensed rise Ḟ (the change of the
filtered |f| over an anchor, low-passed alike), does not outgrow it before the arm is there: the
steps' times at the caps (`reach.edge_times_s`, with every joint within `velocity_fraction` × its
velocity limit) × `time_margin`, after a lead of one anchor and half the time to reach the caps
(`lead_s`). The motion is slower than the caps where the path turns or ends (the speed rule
below), so a path that passes a posture weaker than the start is followed with that rule
(`path_arrivals_s`, from rest); where it would get to a posture after the push outgrows it, the
steps' times grow by the lateness (at least `LATE_FACTOR`) and it plans again, at most
`TIMED_TRIES` times, then takes the keep rule's path. Until the push has been sensed for
`settle_s` (the rise estimate lags a ramp by the two filters) the plans are the keep rule's; the
law replans when the rise changes by more than `replan_force_ratio` either way.

**How it moves.** The independent joints' offsets from q0 of the path's samples are waypoints;
the segment from an anchor heads for the waypoint after the path's sample nearest the anchor
(the last: the target), at a speed (the norm of ω, rad/s)

    v = min(|rate_rad_per_s|, √(2·a·r), r / period, v_corner),   r the distance left along the path,

scaled so that |ω_i| ≤ |rate_rad_per_s_i| and every joint's |D·ω|_j ≤ v_max,j, then within
a·period of the previous segment's ω (a: `max_rate_change_rad_per_s2`, as the force-aware law:
each anchor steps the desired joint rates). The √(2·a·r) term brakes so the motion ends at the
target, and a turn of the path ahead caps the speed too (`corner_speed`: slow enough to turn at
the rate-change limit, braking toward it), so the motion stays on the path where it bends instead
of running on past the corner; within `arrive_rad` of the target the law holds still. The segments move along D·ω exactly in the
independent joints (D[independent] = I), so the path is followed in its own coordinates.
"""

from itertools import pairwise

import numpy as np

from kernel_drake.kinematics import reach
from kernel_drake.kinematics.kernel_law import LinearKernelLaw
from kernel_drake.kinematics.law_config import PlannedConfig

RISE_FLOOR_N_PER_S = 1.0  # timed rule: a rise off the planned one by less than this is no reason to replan
MAX_ROLLOUT_S = 20.0  # timed rule: a path's arrivals are followed this far
TIMED_TRIES = 4  # timed rule: plans on slower steps before the keep rule's path
LATE_FACTOR = 1.25  # timed rule: the steps' times grow by at least this after a path found too slow


def angle_rad(a, b) -> float:
    """The angle (rad) between two nonzero vectors."""
    c = float(np.dot(a, b) / (np.linalg.norm(a) * np.linalg.norm(b)))
    return float(np.arccos(min(1.0, max(-1.0, c))))


def corner_speed(points, a: float, step_rad: float) -> float:
    """The largest speed (rad/s, norm) at `points[0]` from which the motion along the polyline
    `points` (k×m: here, then the path's waypoints ahead) can turn at each of its vertices with the
    rates changing by at most `a` (rad/s²) and leaving the path by at most a step: at a vertex where
    the heading turns by θ (the chords over three waypoints each side, so a grid's staircase is
    straight) the speed is at most v_θ = √(a·step / sin(θ/2)) (the turn's rate change 2·v·sin(θ/2)
    takes 2·v·sin(θ/2)/a, over which the motion runs on about v²·sin(θ/2)/a ≤ step past the
    corner), and before it, braking at a over the distance r to it, √(v_θ² + 2·a·r); ∞ without a turn."""
    points = np.asarray(points, float)
    if len(points) < 3:
        return np.inf
    r = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])
    j = np.arange(1, len(points) - 1)
    before = points[j] - points[np.maximum(j - 3, 0)]
    after = points[np.minimum(j + 3, len(points) - 1)] - points[j]
    norms = np.linalg.norm(before, axis=1) * np.linalg.norm(after, axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        cos = np.clip(np.einsum("ij,ij->i", before, after) / norms, -1.0, 1.0)
        half = np.sin(0.5 * np.arccos(np.where(norms > 0, cos, 1.0)))
        v_turn_sq = np.where(half > 1e-3, a * step_rad / half, np.inf)
    return float(np.sqrt(v_turn_sq + 2.0 * a * r[j]).min())


def toward_waypoint(offsets, here, *, a: float, period_s: float, v_max: float, step_rad: float,
                    arrive_rad: float) -> tuple[int, np.ndarray | None, float]:  # fmt: skip
    """The speed rule of the module docstring at `here` on a path of waypoints `offsets` (k×m, the
    independent joints): (the waypoint nearest `here`, the heading toward the next one, None where the
    motion is within `arrive_rad` of the path's end or on its next waypoint, and the speed, rad/s: at
    most `v_max`, braking at `a` to stop at the end, within a sample period `period_s` of it, and
    slow enough to turn at the corners ahead, `corner_speed`)."""
    k = int(np.argmin(np.linalg.norm(offsets - here, axis=1)))
    ahead = offsets[min(k + 1, len(offsets) - 1) :]
    heading = ahead[0] - here
    left = np.linalg.norm(heading) + np.linalg.norm(np.diff(ahead, axis=0), axis=1).sum()
    if left <= arrive_rad or not np.linalg.norm(heading) > 0:
        return k, None, 0.0
    corner = corner_speed(np.vstack([here, ahead]), a, step_rad)
    return k, heading, min(v_max, np.sqrt(2.0 * a * left), left / period_s, corner)


def path_arrivals_s(points, speed_caps, *, a: float, period_s: float, v_max: float, step_rad: float,
                    arrive_rad: float) -> np.ndarray:  # fmt: skip
    """When (s) the law's motion (`toward_waypoint`, its rates within `a`·`period_s` of the previous
    segment's), from rest at `points[0]`, first comes nearest each of `points` (k×m: a path's
    waypoints in the independent joints), the speed toward waypoint j + 1 at most `speed_caps[j]`
    (rad/s); ∞ where it is not within `MAX_ROLLOUT_S`."""
    points = np.asarray(points, float)
    count = len(points)
    arrival = np.full(count, np.inf)
    arrival[0] = 0.0
    here, omega, t, reached, limit = points[0].copy(), np.zeros(points.shape[1]), 0.0, 0, a * period_s
    rule = dict(a=a, period_s=period_s, v_max=v_max, step_rad=step_rad, arrive_rad=arrive_rad)
    while t < MAX_ROLLOUT_S and reached < count - 1:
        near, heading, speed = toward_waypoint(points, here, **rule)
        if near > reached:
            arrival[reached + 1 : near + 1], reached = t, near
        if heading is None:
            arrival[reached + 1 :] = t
            break
        speed = min(speed, float(speed_caps[min(near + 1, count - 1) - 1]))
        omega = omega + np.clip(speed * heading / np.linalg.norm(heading) - omega, -limit, limit)
        here, t = here + omega * period_s, t + period_s
    return arrival


class PlannedKernelLaw(LinearKernelLaw):
    """The law of the module docstring on top of the linear law's hold rule; `rate_rad_per_s` are
    the caps of |ω_i|, `terms` the sampled manifold through q0 (`reach.ManifoldTerms`)."""

    def __init__(self, arm, independent, rate_rad_per_s, config: PlannedConfig, terms: reach.ManifoldTerms,
                 q0, **hold):  # fmt: skip
        super().__init__(arm, independent, np.abs(np.asarray(rate_rad_per_s, float)), **hold)
        self.config, self.terms = config, terms
        self.q0 = np.asarray(q0, float)
        self._plans: dict = {}
        self.edge_times_s = None  # timed rule: each step's time at the caps (N×K, s)
        if config.rule == "timed":
            self.edge_times_s = reach.edge_times_s(terms.motion.postures_rad, terms.neighbours, self.independent,
                                                   self.omega, self.velocity_cap)  # fmt: skip

    @property
    def velocity_cap(self) -> np.ndarray:
        """Every joint's rate cap (rad/s): `velocity_fraction` × its velocity limit."""
        return self.config.velocity_fraction * np.asarray(self.v_limit, float)

    def lead_s(self, period_s: float) -> float:
        """Timed rule: the time (s) a new plan's motion loses before it runs at the caps — the anchor
        it starts at and, from rest, half the time to reach the caps at `max_rate_change_rad_per_s2`."""
        return period_s + 0.5 * float(np.linalg.norm(self.omega)) / self.config.max_rate_change_rad_per_s2

    def nearest_sample(self, q) -> int:
        """The manifold sample whose independent joints are nearest those of q."""
        offset = np.asarray(q, float)[self.independent] - self.q0[self.independent]
        return int(np.argmin(np.linalg.norm(self.terms.motion.offsets_rad - offset, axis=1)))

    def plan(
        self, start: int, direction_W, force_N: float, rise_N_per_s: float = 0.0, period_s: float = 0.0
    ) -> reach.Plan:
        """The plan from sample `start` for a push of `force_N` along `direction_W` (rising at
        `rise_N_per_s`, for the timed rule, whose motion starts at anchors `period_s` apart; a
        negative rise: not known yet, the keep rule's plan): a pure function of its arguments, kept
        for the anchors that follow it."""
        key = (start, *map(float, direction_W), float(force_N), float(rise_N_per_s), float(period_s))
        if key not in self._plans:
            if len(self._plans) > 256:
                self._plans.clear()
            limits = self.terms.limits_N(direction_W)
            clearance = self.terms.clearance_rad
            if clearance is not None:  # a sample whose way to a neighbour passes the stop margin: off every path
                blocked = clearance < self.limit_margin_rad
                blocked[start] = False
                limits = np.where(blocked, 0.0, limits)
            if self.edge_times_s is not None and rise_N_per_s >= 0:
                self._plans[key] = self.timed_plan(limits, start, force_N, rise_N_per_s, period_s)
            else:
                self._plans[key] = self._keep_plan(limits, start, force_N)
        return self._plans[key]

    def _keep_plan(self, limits_N, start: int, force_N: float) -> reach.Plan:
        """The keep rule's plan (`reach.plan_path`) on the limits `limits_N` from sample `start`."""
        c = self.config
        return reach.plan_path(limits_N, self.terms.neighbours, start, force_N, margin=c.margin, min_gain=c.min_gain,
                               keep_ratio=c.keep_ratio)  # fmt: skip

    def timed_plan(self, limits_N, start: int, force_N: float, rise_N_per_s: float, period_s: float) -> reach.Plan:
        """The timed rule's plan (module docstring): `reach.plan_timed_path` on the steps' times ×
        `time_margin`; a path that passes a posture weaker than the start is followed with the law's
        own speed rule (`path_arrivals_s`), and where it gets to a posture later than that posture
        holds the rising push, the steps' times grow (by the lateness, at least `LATE_FACTOR`) and it
        plans again, `TIMED_TRIES` times, then takes the keep rule's path."""
        c, neighbours = self.config, self.terms.neighbours
        scale, lead_s = c.time_margin, self.lead_s(period_s)
        for _ in range(TIMED_TRIES):
            plan = reach.plan_timed_path(limits_N, neighbours, start, force_N, rise_N_per_s, scale * self.edge_times_s,
                                         margin=c.margin, min_gain=c.min_gain, lead_s=lead_s)  # fmt: skip
            if not plan.moves or (plan.path_limits_N >= plan.start_limit_N).all():
                return plan  # no posture on the way weaker than where it stands: the keep rule's guarantee
            steps = self.step_times_s(plan.path)
            offsets = self.terms.motion.offsets_rad[plan.path]
            caps = np.linalg.norm(np.diff(offsets, axis=0), axis=1) / steps
            arrival = path_arrivals_s(offsets, caps, a=c.max_rate_change_rad_per_s2, period_s=period_s,
                                      v_max=float(np.linalg.norm(self.omega)), step_rad=self.terms.motion.step_rad,
                                      arrive_rad=c.arrive_rad)  # fmt: skip
            late = plan.path_limits_N < c.margin * (force_N + max(rise_N_per_s, 0.0) * (period_s + arrival))
            late[0] = False
            if not late.any():
                return plan
            j = int(np.argmax(late))
            predicted = lead_s + scale * steps[:j].sum()
            scale *= max(LATE_FACTOR, float(np.nan_to_num(arrival[j] / predicted, posinf=4.0)))
        return self._keep_plan(limits_N, start, force_N)

    def step_times_s(self, path) -> np.ndarray:
        """The times (s) of the steps of `path` (sample indices) at the caps (`reach.edge_times_s`)."""
        path = np.asarray(path)
        columns = [int(np.flatnonzero(self.terms.neighbours[u] == v)[0]) for u, v in pairwise(path)]
        return self.edge_times_s[path[:-1], columns]

    def needs_plan(self, planned, push_W, rise_N_per_s: float = 0.0, settled: bool = True) -> bool:
        """True when the filtered push `push_W` (N, W), rising at `rise_N_per_s` (its estimate
        `settled` or not yet), calls for a new plan against `planned` (direction, magnitude[, rise:
        −1 for a plan made before the rise settled]; magnitude 0: none yet)."""
        direction, magnitude, *rise = planned
        force = float(np.linalg.norm(push_W))
        if force < self.config.min_force_N:
            return False
        if magnitude == 0.0:
            return True
        ratio = self.config.replan_force_ratio
        turned = angle_rad(push_W, direction) > self.config.replan_angle_rad
        if self.edge_times_s is not None and rise and rise[0] < 0:
            return bool(turned or force > ratio * magnitude or settled)
        return bool(turned or force > ratio * magnitude or self._rise_changed(rise, rise_N_per_s))

    def _rise_changed(self, planned_rise, rise_N_per_s: float) -> bool:
        """Timed rule: the push's rise is off the planned one (`planned_rise`: [rise] or []) by more than
        `replan_force_ratio`, either way, and by more than `RISE_FLOOR_N_PER_S`."""
        if self.edge_times_s is None or not planned_rise:
            return False
        planned, rise, ratio = (
            max(float(planned_rise[0]), 0.0),
            max(float(rise_N_per_s), 0.0),
            self.config.replan_force_ratio,
        )
        return abs(rise - planned) > RISE_FLOOR_N_PER_S and (rise > ratio * planned or rise < planned / ratio)

    def target_rates(self, q, D, plan: reach.Plan | None, period_s: float) -> np.ndarray:
        """ω (rad/s) toward the next waypoint of `plan` (module docstring), before the rate-change limit."""
        if plan is None or not plan.moves:
            return np.zeros(self.m)
        offsets = self.terms.motion.offsets_rad[plan.path]
        here = np.asarray(q, float)[self.independent] - self.q0[self.independent]
        _, heading, speed = toward_waypoint(offsets, here, a=self.config.max_rate_change_rad_per_s2, period_s=period_s,
                                            v_max=float(np.linalg.norm(self.omega)),
                                            step_rad=self.terms.motion.step_rad, arrive_rad=self.config.arrive_rad)  # fmt: skip
        if heading is None:
            return np.zeros(self.m)
        omega = speed * heading / np.linalg.norm(heading)
        with np.errstate(divide="ignore", invalid="ignore"):
            scale = min(1.0, np.min(self.omega / np.abs(omega)), np.min(self.velocity_cap / np.abs(D @ omega)))
        return omega * scale if np.isfinite(scale) else np.zeros(self.m)

    def rates(self, q, D, plan, period_s: float, omega_previous) -> np.ndarray:
        """`target_rates` within `max_rate_change_rad_per_s2` × `period_s` of `omega_previous`."""
        omega = self.target_rates(q, D, plan, period_s)
        limit = self.config.max_rate_change_rad_per_s2 * period_s
        previous = np.asarray(omega_previous, float)
        return previous + np.clip(omega - previous, -limit, limit)

    def within_velocity_limits(self, D) -> bool:
        """True when D is finite: the planned rates are scaled into the velocity limits themselves."""
        return bool(np.isfinite(D).all())
