"""Where to stand: the reachable posture that holds a push best, and the widest path to it.

A push F·d (F ≥ 0 N, d a unit direction in W) on the last link of an arm that holds its tool pose
X_T(q0) is held, statically, by every posture q of the self-motion manifold whose static limit
F*(q, d) (`kernel_drake.kinematics.capacity.static_limit_N`) is at least F. The postures the arm
can reach while it holds the tool are those of the manifold's *connected component* through q0,
sampled by `capacity.self_motion_postures` (a curve for 7 joints, a grid for 8, every sample
pulled onto the tool pose) and joined by `SelfMotion.neighbours` (the curve's adjacent samples,
the grid's eight).

**The best reachable posture** is the sample of that component with the largest F*(q, d) among
those a path reaches on which every posture still holds the current push with a margin:
F*(q, d) ≥ `margin` × F for every sample after q0 on the path (q0 itself is where the arm stands:
it holds the push or not, the path cannot avoid it). **The widest path** to it maximises the
path's smallest limit (its bottleneck, q0 excluded): a maximin Dijkstra on the node-weighted graph,

    width(q0) = ∞,   width(v) = max over neighbours u of min(width(u), F*(v, d)),

settled in decreasing width (ties: fewer steps first), over the samples that pass the margin
only. The target is the settled sample with the largest F* (ties: the widest, then the nearest
in steps); when it does not improve q0's limit by more than `min_gain` (relative), the plan is to
stand still (the path is q0 alone).

**The timed rule** (`plan_timed_path`): a push that grows while the arm moves is F + Ḟ·t when the
arm gets to a posture t seconds from now, so a posture weaker than the start may be passed if the
arm is past it before the push outgrows it. With each step's time at the caps (`edge_times_s`:
the slowest joint, each independent joint at its rate cap and every joint within its velocity
limit), a Dijkstra on time from q0 admits a sample reached at t when

    F*(q, d) ≥ margin × (F + Ḟ·(lead + t)),

and the target is the admitted sample with the largest F* (ties: the earliest). Shorter arrival is
never worse (the floor only rises with t), so the earliest arrival decides whether a sample is
admitted and the Dijkstra is exact on its own step times. A steady push (Ḟ = 0) may cross any
valley that holds it × the margin; a fast one crosses none it would outgrow.

**Why precomputed terms** (`ManifoldTerms`): the manifold through q0 depends on the tool pose
only, not on the push; its samples' push Jacobians J_p (3×n) and gravity torques g (n) are
computed once, and the limits along any direction are then one product, so a trajectory source
replans in milliseconds under a turning push (`kernel_drake.systems.planned_source`).

**Clearance from the joint limits** (`ManifoldTerms.clearance_rad`): a law that follows a path
moves between its samples, not through them (toward the next sample from wherever it is, across a
grid cell, and a segment between two anchors may overshoot the sample it heads for), so a
dependent joint that changes fast with the independent ones comes nearer its limit than any sample
does. A sample's clearance is its room to the nearest joint limit less twice the largest change of
any joint to a neighbour (the way across a cell, and a segment overshooting by up to a step: at
0.5 rad/s and 50 ms anchors a segment is 0.035 rad of the independent joints, the step 0.05 rad);
a path-following law keeps only the samples whose clearance is at least its own stop margin
(`planned_law.PlannedKernelLaw.plan`).
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass

import numpy as np

from kernel_drake.kinematics import capacity
from kernel_drake.kinematics.law_config import MARGIN, MIN_GAIN


@dataclass(frozen=True)
class ManifoldTerms:
    """The sampled manifold (`motion`), its neighbour table, and per sample the push Jacobian
    (N×3×n, m/rad) and gravity torque (N×n, N·m) of the push point; the effort limits (n, N·m);
    per sample the clearance from the joint limits (rad, module docstring; None: not known)."""

    motion: capacity.SelfMotion
    neighbours: np.ndarray
    push_jacobians: np.ndarray
    gravity_Nm: np.ndarray
    effort_Nm: np.ndarray
    clearance_rad: np.ndarray | None = None

    @staticmethod
    def of(arm, motion: capacity.SelfMotion, point_m) -> ManifoldTerms:
        """The terms of `motion`'s samples for a push at `point_m` (last link's frame)."""
        J = np.array([capacity.push_jacobian_W(arm, q, point_m) for q in motion.postures_rad])
        g = np.array([arm.gravity_torque_Nm(q) for q in motion.postures_rad])
        neighbours = motion.neighbours()
        clearance = limit_clearance_rad(motion.postures_rad, neighbours, arm.q_lower_rad, arm.q_upper_rad)
        return ManifoldTerms(motion, neighbours, J, g, np.asarray(arm.effort_limit_Nm, float), clearance)

    def limits_N(self, direction_W) -> np.ndarray:
        """F* (N) of every sample for the unit direction `direction_W` (3, W): `capacity.limits_from_terms`
        for all samples at once."""
        a = np.einsum("skj,k->sj", self.push_jacobians, np.asarray(direction_W, float))  # τ_j(F) = g_j − a_j·F
        g, tau = self.gravity_Nm, self.effort_Nm[None, :]
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.where(a > 0, (g + tau) / a, np.where(a < 0, (g - tau) / a, np.inf))
        limit = np.maximum(np.nan_to_num(ratio, nan=np.inf, posinf=np.inf).min(axis=1), 0.0)
        return np.where((np.abs(g) > tau).any(axis=1), 0.0, limit)


def limit_clearance_rad(postures_rad, neighbours, lower_rad, upper_rad) -> np.ndarray:
    """Per sample (rad): its room to the nearest joint position limit less twice the largest change
    of any joint to one of its `neighbours` (N×K, −1 padded) — the room left, to first order,
    anywhere within a step of the sample and a step more (module docstring)."""
    postures = np.asarray(postures_rad, float)
    room = np.minimum(postures - np.asarray(lower_rad, float), np.asarray(upper_rad, float) - postures).min(axis=1)
    others = postures[np.maximum(neighbours, 0)]  # N×K×n (−1: the sample itself, no change)
    others = np.where((neighbours >= 0)[..., None], others, postures[:, None, :])
    change = np.abs(others - postures[:, None, :]).max(axis=(1, 2))
    return room - 2.0 * change


def widest_paths(limits_N, neighbours, start: int, floor_N: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The maximin Dijkstra of the module docstring from `start` over the samples whose limit is at
    least `floor_N`: per sample its width (N; −∞ unreached, ∞ at the start), its predecessor on
    the widest path (−1: none) and the path's number of steps."""
    # Plain Python lists in the loop: the same comparisons of the same doubles as on the arrays, several times faster.
    count = len(limits_N)
    limits = np.asarray(limits_N, float)
    table = np.asarray(neighbours)
    open_ = (table >= 0) & (limits[np.maximum(table, 0)] >= floor_N)
    candidates = np.where(open_, table, -1).tolist()  # −1: no neighbour, or one below the floor
    limit = limits.tolist()
    width, previous, steps = [-math.inf] * count, [-1] * count, [0] * count
    width[start] = math.inf
    done = [False] * count
    heap = [(-math.inf, 0, start)]
    while heap:
        _, hops, u = heapq.heappop(heap)
        if done[u]:
            continue
        done[u] = True
        width_u, hops_v = width[u], hops + 1
        for v in candidates[u]:
            if v < 0 or done[v]:
                continue
            w = min(width_u, limit[v])
            if w > width[v] or (w == width[v] and hops_v < steps[v]):
                width[v], previous[v], steps[v] = w, u, hops_v
                heapq.heappush(heap, (-w, hops_v, v))
    width, previous, steps = np.array(width), np.array(previous, dtype=int), np.array(steps, dtype=int)
    return width, previous, steps


def edge_times_s(postures_rad, neighbours, independent, rate_rad_per_s, v_limit_rad_per_s) -> np.ndarray:
    """Per sample and neighbour (N×K, s; ∞ where there is none): the time the step between them takes
    with every independent joint within its `rate_rad_per_s` and every joint within its
    `v_limit_rad_per_s` — the larger of the two quotients, joint by joint."""
    postures = np.asarray(postures_rad, float)
    table = np.asarray(neighbours)
    change = np.abs(postures[np.maximum(table, 0)] - postures[:, None, :])  # N×K×n
    with np.errstate(divide="ignore", invalid="ignore"):
        by_rate = change[..., independent] / np.abs(np.asarray(rate_rad_per_s, float))
        by_limit = change / np.asarray(v_limit_rad_per_s, float)
    times = np.maximum(np.nan_to_num(by_rate, nan=0.0).max(axis=2), np.nan_to_num(by_limit, nan=0.0).max(axis=2))
    return np.where(table >= 0, times, np.inf)


def timed_paths(limits_N, neighbours, start: int, floor_N: float, rise_N_per_s: float, edge_times: np.ndarray,
                lead_s: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
    """The earliest arrivals from `start` (a Dijkstra on time, `edge_times` N×K s) at the samples that
    hold the push when the arm gets there: a sample reached at t (s) is admitted when its limit is at
    least `floor_N` + `rise_N_per_s` × (`lead_s` + t) (module docstring, the timed rule). Per sample
    its arrival (s; ∞ unreached, 0 at the start), its predecessor (−1: none) and the path's steps."""
    count = len(limits_N)
    limit = np.asarray(limits_N, float).tolist()
    table, times = np.asarray(neighbours).tolist(), np.asarray(edge_times, float).tolist()
    rise = max(float(rise_N_per_s), 0.0)
    arrival, previous, steps = [math.inf] * count, [-1] * count, [0] * count
    arrival[start] = 0.0
    done = [False] * count
    heap = [(0.0, 0, start)]
    while heap:
        t_u, hops, u = heapq.heappop(heap)
        if done[u]:
            continue
        done[u] = True
        for v, dt in zip(table[u], times[u]):
            if v < 0 or done[v]:
                continue
            t_v = t_u + dt
            if t_v < arrival[v] and limit[v] >= floor_N + rise * (lead_s + t_v):
                arrival[v], previous[v], steps[v] = t_v, u, hops + 1
                heapq.heappush(heap, (t_v, hops + 1, v))
    return np.array(arrival), np.array(previous, dtype=int), np.array(steps, dtype=int)


@dataclass(frozen=True)
class Plan:
    """Where to stand for a push: `path` (sample indices from the start to the target),
    `path_limits_N` (F* along it, N), the target's `limit_N`, the start's `start_limit_N` and
    the path's `bottleneck_N` (its smallest limit after the start; the target's own when the path
    is the start alone)."""

    path: np.ndarray
    path_limits_N: np.ndarray
    limit_N: float
    start_limit_N: float
    bottleneck_N: float

    @property
    def target(self) -> int:
        """The sample index of the best reachable posture."""
        return int(self.path[-1])

    @property
    def moves(self) -> bool:
        """True when the plan leaves the start."""
        return len(self.path) > 1


def plan_path(limits_N, neighbours, start: int, force_N: float, *, margin: float = MARGIN,
              min_gain: float = MIN_GAIN, keep_ratio: float = 0.0) -> Plan:  # fmt: skip
    """The best reachable sample and the widest path to it (module docstring) for a push of
    `force_N` whose limits on the samples are `limits_N`; every sample on the path also holds at
    least `keep_ratio` × the start's limit (1: no posture on the way is weaker than the start)."""
    limits_N = np.asarray(limits_N, float)
    floor_N = max(margin * force_N, keep_ratio * float(limits_N[start]))
    width, previous, steps = widest_paths(limits_N, neighbours, start, floor_N)
    reached = np.flatnonzero(np.isfinite(width) | (np.arange(len(width)) == start))
    # The largest limit, then the widest path, then the fewest steps.
    order = np.lexsort((steps[reached], -width[reached], -limits_N[reached]))
    return _plan_to(limits_N, start, int(reached[order[0]]), previous, min_gain)


def plan_timed_path(limits_N, neighbours, start: int, force_N: float, rise_N_per_s: float, edge_times: np.ndarray, *,
                    margin: float = MARGIN, min_gain: float = MIN_GAIN, lead_s: float = 0.0) -> Plan:  # fmt: skip
    """The best sample reachable by the timed rule (module docstring) for a push of `force_N` rising at
    `rise_N_per_s`, and the earliest path to it (`timed_paths`, the floor and the rise × `margin`)."""
    limits_N = np.asarray(limits_N, float)
    arrival, previous, _steps = timed_paths(limits_N, neighbours, start, margin * force_N, margin * rise_N_per_s,
                                           edge_times, lead_s)  # fmt: skip
    reached = np.flatnonzero(np.isfinite(arrival))
    # The largest limit, then the earliest arrival.
    order = np.lexsort((arrival[reached], -limits_N[reached]))
    return _plan_to(limits_N, start, int(reached[order[0]]), previous, min_gain)


def _plan_to(limits_N: np.ndarray, start: int, target: int, previous: np.ndarray, min_gain: float) -> Plan:
    """The plan to `target` along the predecessors `previous`, or standing still at `start` when the
    target does not beat it by more than `min_gain`."""
    if limits_N[target] <= (1.0 + min_gain) * limits_N[start]:
        target = start
    path = [target]
    while path[-1] != start:
        path.append(int(previous[path[-1]]))
    path = np.array(path[::-1])
    bottleneck = float(limits_N[path[1:]].min()) if len(path) > 1 else float(limits_N[start])
    return Plan(path, limits_N[path], float(limits_N[target]), float(limits_N[start]), bottleneck)


@dataclass(frozen=True)
class BestPosture:
    """`best_posture`'s answer: the plan, the posture (n, rad), the path's postures (k×n, rad)
    and the manifold terms it was searched on."""

    plan: Plan
    posture_rad: np.ndarray
    path_rad: np.ndarray
    terms: ManifoldTerms


def best_posture(arm, q0, independent, force_W, point_m, *, margin: float = MARGIN, min_gain: float = MIN_GAIN,
                 terms: ManifoldTerms | None = None, **walk_options) -> BestPosture:  # fmt: skip
    """The best reachable posture for the push `force_W` (3, N, W: direction and magnitude) at
    `point_m` of an arm holding its tool at X_T(q0), and the widest path to it (module
    docstring); `terms` reuses a sampled manifold through q0, else `walk_options` go to
    `capacity.self_motion_postures`."""
    force_W = np.asarray(force_W, float)
    magnitude = float(np.linalg.norm(force_W))
    if magnitude == 0.0:
        raise ValueError("the force has no direction (it is zero)")
    if terms is None:
        terms = ManifoldTerms.of(arm, capacity.self_motion_postures(arm, q0, independent, **walk_options), point_m)
    limits = terms.limits_N(force_W / magnitude)
    plan = plan_path(limits, terms.neighbours, terms.motion.start, magnitude, margin=margin, min_gain=min_gain)
    postures = terms.motion.postures_rad
    return BestPosture(plan, postures[plan.target], postures[plan.path], terms)
