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
    "planned: {surprise: 1.0}": "surprise",
}


@pytest.mark.parametrize("kernel", sorted(HOSTILE))
def test_hostile_planned_fields_are_one_line_errors(kernel):
    message = kernel_field_error(kernel)
    assert HOSTILE[kernel] in message, message
