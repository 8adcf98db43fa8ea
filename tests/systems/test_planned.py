"""The planned kernel law (`kernel.law: planned`): under a push the 8-joint arm self-moves toward the
best reachable posture with the tool held; without a push it stands still; its scenario fields."""

import numpy as np
import pytest

from kernel_drake.kinematics import reach
from kernel_drake.kinematics.capacity import static_limit_N
from kernel_drake.sim.builder import build_diagram, run_built
from kernel_drake.sim.scenario import load_scenario
from kernel_drake.systems.planned_source import PlannedTrajectorySource
from kernel_drake.systems.watchdog import HELD_DEVIATION_M, HELD_DEVIATION_RAD

from helpers import DIAGRAMS, kernel_field_error

EIGHT = DIAGRAMS / "force_aware_push_arm8.yaml"
BELOW = np.array([0.0, 0.0, 1.0])


def _planned(peak_N: float, duration_s: float = 1.0):
    overrides = ("kernel.law=planned", f"duration_s={duration_s}", "stop.criterion=held", f"pushes[0].peak_N={peak_N}",
                 "pushes[0].start_s=0.05", "pushes[0].rise_s=0.1", "pushes[0].hold_s=5.0")  # fmt: skip
    return load_scenario(EIGHT, overrides=overrides)


def test_under_a_push_the_arm_moves_toward_the_best_posture_with_the_tool_held():
    scenario = _planned(60.0)
    diagram, handles = build_diagram(scenario)
    source, arm, q0 = handles.source, handles.arm, handles.q0
    assert isinstance(source, PlannedTrajectorySource) and source.HasInputPort("wrench_sensor")
    point = scenario.pushes[0].point_m
    best = reach.best_posture(arm, q0, source.law.independent, 60.0 * BELOW, point, terms=source.law.terms)
    assert best.plan.moves and best.plan.limit_N > 1.5 * best.plan.start_limit_N, best.plan
    run = run_built(scenario, diagram, handles)
    assert run.stats["stopped_early"] is None, run.stats["stopped_early"]
    assert run.orientation_error_rad["measured"].max() <= HELD_DEVIATION_RAD
    assert np.linalg.norm(run.position_error_m["measured"], axis=1).max() <= HELD_DEVIATION_M
    # It self-moves (along a widest path planned from the sensed, low-passed push as it rose).
    ind = source.law.independent
    assert np.linalg.norm(run.q_rad[-1][ind] - q0[ind]) > 0.1
    before, after = (static_limit_N(arm, q, BELOW, point) for q in (q0, run.q_rad[-1]))
    assert after > 1.02 * before, (before, after)


def test_without_a_push_the_planned_law_stands_still():
    scenario = _planned(0.0, duration_s=0.5)
    run = run_built(scenario, *build_diagram(scenario))
    assert run.stats["stopped_early"] is None
    assert np.abs(run.q_d_rad - run.q_d_rad[0]).max() == 0.0


# The 8-joint arm of the envelope on the local maximum (126.2 N from below) of q0's self-motion
# nearest q0: behind it a valley of 106-110 N, beyond that postures of up to 243 N.
LOCAL_MAXIMUM_RAD = [-0.3811, 0.3412, -0.0, 0.4991, -0.5792, -1.2551, 0.4518, -1.0001]
FAST = ("kernel.period_s=0.02", "kernel.rate_rad_per_s=[2.0, 2.0]", "kernel.planned.max_rate_change_rad_per_s2=4.0",
        "kernel.planned.velocity_fraction=0.6", "kernel.manifold_iterations=1")  # fmt: skip


def _from_the_local_maximum(rule: str, peak_N: float, rise_s: float, duration_s: float):
    """A run of the planned law (`rule`) from the local maximum, pushed from below up to `peak_N` over
    `rise_s`, held; its posture's static limit from below (N) at every 10th log sample and the push's."""
    overrides = ("kernel.law=planned", f"kernel.planned.rule={rule}", *FAST, "servo.force_feedforward=last_link",
                 "stop.criterion=held", f"arm.q0_rad={LOCAL_MAXIMUM_RAD}", f"duration_s={duration_s}",
                 "pushes[0].direction=below", f"pushes[0].peak_N={peak_N}", "pushes[0].start_s=0.05",
                 f"pushes[0].rise_s={rise_s}", "pushes[0].hold_s=5.0", "pushes[0].fall_s=0.0")  # fmt: skip
    scenario = load_scenario(DIAGRAMS / "arm8_frontal_push.yaml", overrides=overrides)
    diagram, handles = build_diagram(scenario)
    run = run_built(scenario, diagram, handles)
    limits = np.array([static_limit_N(handles.arm, q, BELOW, [0.1, 0.0, 0.0]) for q in run.q_rad[::10]])
    return run, limits, np.linalg.norm(run.push_W_N[::10], axis=1)


def test_the_timed_rule_crosses_a_valley_a_steady_push_does_not_outgrow_where_the_keep_rule_stays():
    run, limits, push = _from_the_local_maximum("timed", 90.0, 0.1, 2.5)
    assert run.stats["stopped_early"] is None, run.stats["stopped_early"]
    assert limits.min() < 0.9 * limits[0], "the timed rule goes through the valley behind the local maximum"
    assert (limits[push > 0] >= reach.MARGIN * push[push > 0] - 1.0).all(), "every posture on the way holds 90 N × 1.1"
    kept, kept_limits, _ = _from_the_local_maximum("keep", 90.0, 0.1, 2.5)
    assert kept.stats["stopped_early"] is None, kept.stats["stopped_early"]
    assert kept_limits.min() >= 0.99 * kept_limits[0], "the keep rule passes no posture weaker than its start"


def test_the_timed_rule_does_not_cross_where_the_rising_push_would_outgrow_the_valley():
    # 125 N over 1.5 s (83 N/s): past the valley's 106 N before the arm could be through it
    run, limits, push = _from_the_local_maximum("timed", 125.0, 1.5, 1.5)
    assert run.stats["stopped_early"] is None, run.stats["stopped_early"]
    assert (limits >= push).all(), "the posture holds the push at every instant"
    angles, dp = run.deviation()
    assert angles.max() <= HELD_DEVIATION_RAD and np.linalg.norm(dp, axis=1).max() <= HELD_DEVIATION_M


HOSTILE = {
    "law: planned\n  period_s: 0.0": "kernel.period_s: the planned law re-anchors",
    "law: planned\n  integration: midpoint": "kernel.integration: the planned law",
    "law: planned\n  method: pseudoinverse": "kernel.law: planned is a kernel law",
    "planned: {margin: 0.9}": "kernel.planned.margin: must be at least 1",
    "planned: {replan_angle_rad: 0.0}": "kernel.planned.replan_angle_rad",
    "planned: {min_force_N: .nan}": "kernel.planned.min_force_N",
    "planned: {step_rad: 1.0}": "kernel.planned.step_rad: must be at most 0.2 rad",
    "planned: {max_steps: 0}": "kernel.planned.max_steps",
    "planned: {keep_ratio: 1.5}": "kernel.planned.keep_ratio: must be at most 1",
    "planned: {keep_ratio: -0.1}": "kernel.planned.keep_ratio",
    "planned: {rule: widest}": "kernel.planned.rule: unknown 'widest'; one of keep, timed",
    "planned: {time_margin: 0.5}": "kernel.planned.time_margin: must be at least 1",
    "planned: {velocity_fraction: 1.2}": "kernel.planned.velocity_fraction: must be at most 1",
    "planned: {velocity_fraction: 0.0}": "kernel.planned.velocity_fraction",
    "planned: {settle_s: -0.1}": "kernel.planned.settle_s",
    "planned: {surprise: 1.0}": "surprise",
}


@pytest.mark.parametrize("kernel", sorted(HOSTILE))
def test_hostile_planned_fields_are_one_line_errors(kernel):
    message = kernel_field_error(kernel)
    assert HOSTILE[kernel] in message, message
