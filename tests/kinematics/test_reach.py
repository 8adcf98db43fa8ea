"""The best reachable posture and the widest path to it (`kernel_drake.kinematics.reach`) against a
brute-force scan of the 7-joint arm's self-motion arc, and on the 8-joint grid."""

import numpy as np
import pytest

from kernel_drake.kinematics import capacity, reach
from kernel_drake.kinematics.planned_law import PlannedConfig, PlannedKernelLaw, corner_speed
from kernel_drake.robot.arm import load_arm
from kernel_drake.sim.scenario import load_scenario
from kernel_drake.studies.points import sphere_directions

from helpers import DIAGRAMS

POINT_M = [0.1, 0.0, 0.0]


def _arm(name):
    scenario = load_scenario(DIAGRAMS / name)
    arm = load_arm(**scenario.arm.model_arguments())
    return arm, scenario.arm.start(arm), scenario.kernel.independent_indices(arm)


@pytest.fixture(scope="module")
def arc():
    arm, q0, independent = _arm("paper_frontal_push.yaml")
    motion = capacity.self_motion_postures(arm, q0, independent)
    return arm, q0, independent, reach.ManifoldTerms.of(arm, motion, POINT_M)


def _brute_force(limits, start, floor_N, min_gain):
    """On the arc (samples in walk order) a path is the run of samples between the start and its
    end: the end with the largest limit whose run (start excluded) stays at or above the floor."""
    best = start
    for end in range(len(limits)):
        run = range(start + 1, end + 1) if end > start else range(end, start)
        if all(limits[i] >= floor_N for i in run) and limits[end] > limits[best]:
            best = end
    if limits[best] <= (1 + min_gain) * limits[start]:
        best = start
    step = 1 if best >= start else -1
    return list(range(start, best + step, step))


def test_the_widest_path_on_the_7_joint_arc_is_the_brute_force_scans(arc):
    arm, _, _, terms = arc
    start = terms.motion.start
    directions = np.array([*sphere_directions(40), [-1.0, 0, 0], [0, 0, 1.0], [0, -1.0, 0]])
    moved = blocked = 0
    for d in directions:
        limits = np.array([capacity.static_limit_N(arm, q, d, POINT_M) for q in terms.motion.postures_rad])
        assert np.allclose(terms.limits_N(d), limits, rtol=1e-12), d
        for fraction in (0.5, 0.9):  # the push held at q0 by half or 0.9 of its limit, × the margin
            force_N = fraction * limits[start]
            plan = reach.plan_path(limits, terms.neighbours, start, force_N)
            expected = _brute_force(limits, start, reach.MARGIN * force_N, reach.MIN_GAIN)
            assert plan.path.tolist() == expected, (d, fraction)
            assert plan.limit_N == limits[expected[-1]] and plan.start_limit_N == limits[start]
            assert (plan.path_limits_N[1:] >= reach.MARGIN * force_N).all()
            moved += plan.moves
            whole = reach.plan_path(limits, terms.neighbours, start, 0.0)
            blocked += plan.limit_N < whole.limit_N
    assert moved > 10, f"only {moved} plans left q0"
    assert blocked > 0, "no push was large enough for the margin to cut the arc"


def test_best_posture_holds_the_tool_pose_and_beats_q0(arc):
    arm, q0, independent, terms = arc
    d = np.array([0.0, 0.0, 1.0])
    force_N = 0.5 * capacity.static_limit_N(arm, q0, d, POINT_M)
    best = reach.best_posture(arm, q0, independent, force_N * d, POINT_M, terms=terms)
    assert best.plan.limit_N == pytest.approx(capacity.static_limit_N(arm, best.posture_rad, d, POINT_M), rel=1e-12)
    assert best.plan.limit_N >= best.plan.start_limit_N
    assert np.allclose(best.path_rad[0], q0) and np.allclose(best.path_rad[-1], best.posture_rad)
    X = arm.tool_pose(q0)
    for q in best.path_rad:
        assert np.allclose(arm.tool_pose(q).GetAsMatrix4(), X.GetAsMatrix4(), atol=1e-6)
    with pytest.raises(ValueError, match="no direction"):
        reach.best_posture(arm, q0, independent, [0.0, 0.0, 0.0], POINT_M, terms=terms)


def test_on_the_8_joint_grid_the_path_is_a_chain_of_neighbours_above_the_floor():
    arm, q0, independent = _arm("arm8_frontal_push.yaml")
    terms = reach.ManifoldTerms.of(arm, capacity.self_motion_postures(arm, q0, independent, step_rad=0.1,
                                                                       max_steps=8), POINT_M)  # fmt: skip
    start = terms.motion.start
    for d in sphere_directions(12):
        limits = terms.limits_N(d)
        force_N = 0.6 * limits[start]
        plan = reach.plan_path(limits, terms.neighbours, start, force_N)
        for u, v in zip(plan.path[:-1], plan.path[1:]):
            assert v in terms.neighbours[u]
        assert (plan.path_limits_N[1:] >= reach.MARGIN * force_N).all()
        # No sample above the floor that the floor's component reaches has a larger limit.
        width, _, _ = reach.widest_paths(limits, terms.neighbours, start, reach.MARGIN * force_N)
        reached = np.isfinite(width)
        assert plan.limit_N >= limits[reached].max() or plan.limit_N == limits[start]
        # The bottleneck is the widest: no reached sample's width at the target beats it.
        if plan.moves:
            assert plan.bottleneck_N == pytest.approx(width[plan.target])


def test_a_path_that_keeps_the_start_passes_no_weaker_posture():
    arm, q0, independent = _arm("arm8_frontal_push.yaml")
    terms = reach.ManifoldTerms.of(arm, capacity.self_motion_postures(arm, q0, independent), POINT_M)
    start, detours = terms.motion.start, 0
    for d in sphere_directions(24):
        limits = terms.limits_N(d)
        free = reach.plan_path(limits, terms.neighbours, start, 5.0)
        kept = reach.plan_path(limits, terms.neighbours, start, 5.0, keep_ratio=1.0)
        assert (kept.path_limits_N >= limits[start]).all(), d
        assert kept.limit_N <= free.limit_N
        detours += bool((free.path_limits_N < limits[start]).any())
    assert detours > 0, "some free path passes a posture weaker than the start: the rule has something to keep"


def test_a_samples_clearance_is_its_room_to_the_limits_less_twice_its_largest_step(arc):
    arm, _, _, terms = arc
    postures, neighbours = terms.motion.postures_rad, terms.neighbours
    lo, hi = arm.q_lower_rad, arm.q_upper_rad
    for i in (0, terms.motion.start, len(postures) - 1):
        room = min(np.min(postures[i] - lo), np.min(hi - postures[i]))
        steps = [np.max(np.abs(postures[j] - postures[i])) for j in neighbours[i] if j >= 0]
        assert terms.clearance_rad[i] == pytest.approx(room - 2.0 * max(steps), abs=1e-12), i
    # a toy: two joints, limits ±1; the sample at 0.9 steps 0.1 to its neighbour, so 0.1 − 2·0.1
    toy = reach.limit_clearance_rad(np.array([[0.8, 0.0], [0.9, 0.0]]), np.array([[1], [0]]), [-1, -1], [1, 1])
    assert toy == pytest.approx([0.2 - 0.2, 0.1 - 0.2])


def test_the_planned_law_keeps_its_paths_clear_of_its_own_stop_margin(arc):
    arm, q0, independent, terms = arc
    margin = 0.1
    law = PlannedKernelLaw(arm, independent, [0.5], PlannedConfig(), terms, q0, limit_margin_rad=margin)
    for d in np.array([*sphere_directions(40), [-1.0, 0, 0], [0, 0, 1.0], [0, -1.0, 0]]):
        plan = law.plan(terms.motion.start, d, 1.0)
        assert (terms.clearance_rad[plan.path[1:]] >= margin).all(), d


def test_the_speed_before_a_turn_lets_the_motion_turn_within_its_rate_change():
    a, step = 2.0, 0.05
    straight = np.outer(np.arange(10), [step, 0.0])
    assert corner_speed(straight, a, step) == np.inf
    right_angle = np.sqrt(a * step / np.sin(np.pi / 4))  # v_90 at the corner itself
    # a grid's straight line at 18.4° (steps E, E, NE): its waypoints' three-step chords are one line
    # inside it, only its ends' shorter chords see a turn, a slight one
    staircase = np.cumsum([[0, 0]] + [[step, 0.0], [step, 0.0], [step, step]] * 4, axis=0)
    assert corner_speed(staircase, a, step) > 2.0 * right_angle
    corner = np.vstack([straight, straight[-1] + np.outer(np.arange(1, 10), [0.0, step])])  # 90° at r = 0.45
    r = 9 * step
    # braking toward the turn, which the three-step chords see from two waypoints before the corner
    cap = corner_speed(corner, a, step)
    assert np.sqrt(right_angle**2 + 2 * a * (r - 2 * step)) <= cap <= np.sqrt(right_angle**2 + 2 * a * r), cap
    assert corner_speed(corner[8:], a, step) < cap  # nearer the turn, slower


# A chain of six samples, 0.1 s a step: a valley (105 N) between the start (110 N) and a far 200 N.
CHAIN_LIMITS_N = np.array([110.0, 120.0, 105.0, 105.0, 105.0, 200.0])
CHAIN = np.array([[1, -1], [0, 2], [1, 3], [2, 4], [3, 5], [4, -1]])
CHAIN_TIMES_S = np.where(CHAIN >= 0, 0.1, np.inf)


def test_the_timed_rule_crosses_a_valley_the_push_does_not_outgrow_and_the_keep_rule_does_not():
    # 90 N × 1.1 = 99 N now; rising at 10 N/s (× 1.1) the valley's last sample, reached at 0.4 s,
    # needs 99 + 11 × 0.4 = 103.4 N ≤ 105 N: crossed, to the far 200 N.
    slow = reach.plan_timed_path(CHAIN_LIMITS_N, CHAIN, 0, 90.0, 10.0, CHAIN_TIMES_S)
    assert slow.path.tolist() == [0, 1, 2, 3, 4, 5] and slow.limit_N == 200.0
    # At 30 N/s the valley's first sample, at 0.2 s, needs 99 + 33 × 0.2 = 105.6 N > 105 N: the nearer 120 N.
    fast = reach.plan_timed_path(CHAIN_LIMITS_N, CHAIN, 0, 90.0, 30.0, CHAIN_TIMES_S)
    assert fast.path.tolist() == [0, 1] and fast.limit_N == 120.0
    # A lead of 0.5 s before the motion is at speed: 99 + 11 × (0.5 + 0.4) = 108.9 N > 105 N.
    late = reach.plan_timed_path(CHAIN_LIMITS_N, CHAIN, 0, 90.0, 10.0, CHAIN_TIMES_S, lead_s=0.5)
    assert late.path.tolist() == [0, 1]
    kept = reach.plan_path(CHAIN_LIMITS_N, CHAIN, 0, 90.0, keep_ratio=1.0)
    assert kept.path.tolist() == [0, 1], "the keep rule never passes the 105 N valley below the start's 110 N"


def test_a_steps_time_is_its_slowest_joint_at_its_cap():
    postures = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.5], [0.1, 0.2, 0.5]])
    neighbours = np.array([[1, -1], [0, 2], [1, -1]])
    # independent joints 0 and 1 capped at 1 and 2 rad/s; every joint's limit 1, 1, 2 rad/s
    times = reach.edge_times_s(postures, neighbours, [0, 1], [1.0, 2.0], [1.0, 1.0, 2.0])
    assert times[0, 0] == pytest.approx(0.25)  # joint 2's 0.5 rad at 2 rad/s, not joint 0's 0.1 s
    assert times[1, 1] == pytest.approx(0.2)  # joint 1's 0.2 rad within its 1 rad/s limit (its cap is 2 rad/s)
    assert np.isinf(times[0, 1]) and np.isinf(times[2, 1])


def test_on_the_8_joint_grid_every_timed_path_holds_the_rising_push_when_it_gets_there():
    arm, q0, independent = _arm("arm8_frontal_push.yaml")
    terms = reach.ManifoldTerms.of(arm, capacity.self_motion_postures(arm, q0, independent), POINT_M)
    start, crossed = terms.motion.start, 0
    times = reach.edge_times_s(
        terms.motion.postures_rad, terms.neighbours, independent, [2.0, 2.0], arm.v_limit_rad_per_s
    )
    for d in sphere_directions(24):
        limits = terms.limits_N(d)
        force_N, rise_N_per_s = 0.5 * limits[start], limits[start] / 3.0
        plan = reach.plan_timed_path(limits, terms.neighbours, start, force_N, rise_N_per_s, times)
        t_s = 0.0
        for u, v in zip(plan.path[:-1], plan.path[1:]):
            column = list(terms.neighbours[u]).index(v)
            t_s += times[u, column]
            assert limits[v] >= reach.MARGIN * (force_N + rise_N_per_s * t_s), (d, v, t_s)
        kept = reach.plan_path(limits, terms.neighbours, start, force_N, keep_ratio=1.0)
        crossed += bool((plan.path_limits_N < limits[start]).any() and plan.limit_N > kept.limit_N)
    assert crossed > 0, "somewhere the timed rule crosses a valley the keep rule refuses, to a stronger posture"
