"""The force-aware kernel law (kernel_drake/force_aware.py): diagram-level physics and its scenario fields."""

import json

import numpy as np
import pytest

from kernel_drake.apps import force_aware_push, run_scenario
from kernel_drake.data import DIAGRAMS_DIR, MODELS_DIR
from kernel_drake.experiments import envelope
from kernel_drake.experiments import force_aware_compare as compare
from kernel_drake.kinematics.capacity import static_limit_N
from kernel_drake.kinematics.force_aware import (
    ForceAwareConfig,
    ForceAwareKernelLaw,
    margins_along,
    torque_margin,
)
from kernel_drake.kinematics.kernel_law import HoldReason
from kernel_drake.kinematics.sensibility import jacobian
from kernel_drake.robot.arm import load_arm
from kernel_drake.sim.builder import build_diagram, run_built, simulate
from kernel_drake.sim.scenario import ScenarioError, load_scenario, loads_scenario
from kernel_drake.studies.points import sphere_directions
from kernel_drake.systems.force_aware_source import ForceAwareTrajectorySource
from kernel_drake.systems.pushes import push_direction_W

from helpers import kernel_field_error, panda_urdf

SEVEN = DIAGRAMS_DIR / "force_aware_push.yaml"
EIGHT = DIAGRAMS_DIR / "force_aware_push_arm8.yaml"


def held(run):
    """(max orientation deviation rad, max position deviation m, longest saturation s) against
    the reference pose: the issue's 'held' numbers."""
    saturation_s, _ = compare._longest_true_s(run.saturated.any(axis=1), run.t_s)
    p = np.linalg.norm(run.position_error_m["measured"], axis=1)
    return run.orientation_error_rad["measured"].max(), p.max(), saturation_s


def tool_still(arm, run):
    """max |J(q_a)·q̇_d| / |q̇_d| over the moving samples (q_a the anchor of the segment), and
    their count: q̇_d = D(q_a)·ω lies in SF_0 at the anchor."""
    moving = np.flatnonzero(np.linalg.norm(run.v_d_rad_per_s, axis=1) > 1e-6)
    ratios = [
        np.linalg.norm(jacobian(arm, run.anchor_q_rad[i]) @ run.v_d_rad_per_s[i]) / np.linalg.norm(run.v_d_rad_per_s[i])
        for i in moving
    ]
    return max(ratios, default=0.0), moving.size


def test_the_static_limit_is_where_the_first_joint_reaches_its_effort_limit():
    arm = load_arm()
    scenario = load_scenario(SEVEN)
    q0, d = np.array(scenario.arm.q0_rad), push_direction_W(scenario.pushes[0])
    limit = static_limit_N(arm, q0, d, scenario.pushes[0].point_m)
    J_v = jacobian(arm, q0)[3:]
    for F, inside in ((limit * (1 - 1e-9), True), (limit * (1 + 1e-6), False)):
        tau = arm.gravity_torque_Nm(q0) - J_v.T @ (F * d)
        assert (np.abs(tau) <= arm.effort_limit_Nm).all() == inside, (F, tau / arm.effort_limit_Nm)
    # The shipped push is 1.5 × the start's limit, and the start holds its own weight comfortably.
    assert scenario.pushes[0].peak_N == pytest.approx(1.5 * limit, rel=2e-3)
    assert torque_margin(arm, q0, np.zeros(6), 40.0) > scenario.kernel.force_aware.comfortable_margin


def test_a_push_beyond_the_start_posture_is_held_by_self_motion_with_the_tool_still():
    scenario = load_scenario(SEVEN)
    diagram, handles = build_diagram(scenario)
    run = run_built(scenario, diagram, handles)
    arm = handles.arm
    assert run.stats["stopped_early"] is None
    orientation, position, saturation = held(run)
    assert orientation <= 5e-3 and position <= 2e-3 and saturation <= 0.010, (orientation, position, saturation)
    # The self-motion is in SF_0: J·q̇_d = 0 at every anchor; within a 50 ms segment the straight
    # line leaves the pose to second order (≤ 2 mrad), removed at the next anchor (manifold step).
    ratio, moving = tool_still(arm, run)
    assert moving > 100 and ratio < 1e-9, (moving, ratio)
    assert run.orientation_error_rad["theoretical"].max() < 2e-3
    assert np.linalg.norm(run.position_error_m["theoretical"], axis=1).max() < 2e-4
    # It moved to a posture that holds the push: its static limit exceeds the peak push.
    d = push_direction_W(scenario.pushes[0])
    assert static_limit_N(arm, run.q_rad[-1], d, scenario.pushes[0].point_m) > 1.2 * scenario.pushes[0].peak_N
    assert abs(run.q_rad[-1, 6] - run.q_rad[0, 6]) > 0.5
    # Each anchor changes the rate by at most max_rate_change × period (no torque step to follow at once).
    k = scenario.kernel
    steps = np.abs(np.diff(run.v_d_rad_per_s[:, 6]))
    assert steps.max() <= k.force_aware.max_rate_change_rad_per_s2 * k.period_s + 1e-12, steps.max()
    # Holding still under the same push saturates and the tool leaves the criterion.
    still = simulate(compare.load_method(SEVEN, "holding_still"))
    orientation, position, saturation = held(still)
    assert saturation > 0.5 and orientation > 0.1, (orientation, position, saturation)


def test_under_a_constant_push_the_margin_rises_and_the_law_slows_down():
    # 85 % of the start's static limit, applied in 0.2 s and then constant: uncomfortable, not saturating.
    text = SEVEN.read_text().replace("peak_N: 124.3", "peak_N: 70.4").replace("rise_s: 5.0", "rise_s: 0.2")
    text = text.replace("hold_s: 1.5", "hold_s: 5.0").replace("duration_s: 7.0", "duration_s: 3.0")
    scenario = loads_scenario(text, source=str(SEVEN))
    diagram, handles = build_diagram(scenario)
    run = run_built(scenario, diagram, handles)
    after = run.t_s >= 0.75  # the push constant since 0.7 s
    assert np.allclose(np.linalg.norm(run.push_W_N[after], axis=1), 70.4)
    margin = margins_along(handles.arm, run.q_rad[after], run.wrench_sensor[after], 40.0)
    assert margin[0] < 0.2 and margin[-1] > margin[0] + 0.1, (margin[0], margin[-1])
    samples = margin[::20]  # every 0.1 s
    assert (np.diff(samples) > -2e-3).all(), np.diff(samples).min()
    orientation, position, saturation = held(run)
    assert orientation <= 5e-3 and position <= 2e-3 and saturation == 0.0
    # The gate closes as the margin nears the comfortable one: the self-motion slows to a stop.
    assert margin[-1] < scenario.kernel.force_aware.comfortable_margin
    rate = np.abs(run.v_d_rad_per_s[after, 6])
    assert rate[-1] < 0.1 * rate.max(), (rate[-1], rate.max())


def test_with_no_push_the_law_commands_zero_rate():
    scenario = loads_scenario(SEVEN.read_text().replace("duration_s: 7.0", "duration_s: 1.0"), source=str(SEVEN))
    scenario.pushes = []
    run = simulate(scenario)
    assert np.abs(run.v_d_rad_per_s).max() == 0.0
    assert np.abs(run.q_d_rad - run.q_d_rad[0]).max() == 0.0
    assert (run.anchor_status == HoldReason.MOVING).all() and run.anchor_count[-1] > 10


def test_the_8_joint_arm_follows_a_2d_gradient():
    arm = load_arm(MODELS_DIR / "arm8_8dof.urdf")
    scenario = load_scenario(EIGHT)
    d = push_direction_W(scenario.pushes[0])
    # At the 8-joint paper start (diagrams/arm8_push_below.yaml) both components of ∇m are non-zero.
    q0 = np.array(load_scenario(DIAGRAMS_DIR / "arm8_push_below.yaml").arm.q0_rad)
    independent = [arm.joint_index(j) for j in scenario.kernel.independent_joints]
    config = ForceAwareConfig()
    law = ForceAwareKernelLaw(arm, independent, [0.5, 0.5], config, min_singular_value=0.01)
    F_T = np.r_[0.0, 0.0, 0.0, 1.2 * static_limit_N(arm, q0, d, scenario.pushes[0].point_m) * d]
    D, status, _ = law.direction(q0)
    assert status == HoldReason.MOVING and D.shape == (8, 2)
    # The gradient along the two kernel columns is the joint-space gradient projected on them.
    h, sharp = 1e-6, config.softmin_sharpness
    full = np.array([(torque_margin(arm, q0 + h * e, F_T, sharp) - torque_margin(arm, q0 - h * e, F_T, sharp)) / (2 * h)
                     for e in np.eye(8)])  # fmt: skip
    gradient = law.gradient(q0, D, F_T)
    assert np.allclose(gradient, D.T @ full, rtol=1e-5, atol=1e-7), (gradient, D.T @ full)
    assert np.abs(gradient).min() > 1e-2, gradient  # a genuinely 2-D gradient
    # The rates are the steepest ascent within SF_0, k·(DᵀD)⁻¹·∇m, saturated, and raise the margin.
    omega = law.rates(q0, D, F_T, 0.05)
    direction = np.linalg.solve(D.T @ D, gradient)
    assert np.allclose(omega / np.linalg.norm(omega), direction / np.linalg.norm(direction), atol=1e-12)
    assert np.abs(omega).max() <= 0.5 + 1e-12
    assert torque_margin(arm, q0 + 0.05 * D @ omega, F_T, sharp) > torque_margin(arm, q0, F_T, sharp)
    # In the diagram both independent joints move and the push is held.
    run = simulate(scenario)
    orientation, position, saturation = held(run)
    assert orientation <= 5e-3 and position <= 2e-3 and saturation <= 0.010, (orientation, position, saturation)
    travel = np.abs(run.q_rad[-1, independent] - run.q_rad[0, independent])
    assert (travel > 0.05).all(), travel


def test_the_wrench_input_exists_only_for_the_force_aware_law():
    _, handles = build_diagram(load_scenario(DIAGRAMS_DIR / "paper_frontal_push.yaml"))
    assert not handles.source.HasInputPort("wrench_sensor")
    diagram, handles = build_diagram(load_scenario(SEVEN))
    source = handles.source
    assert isinstance(source, ForceAwareTrajectorySource)
    port = source.GetInputPort("wrench_sensor")
    upstream = diagram.connection_map()[(source, port.get_index())]
    assert upstream[0] is handles.sensor and handles.sensor.get_output_port(upstream[1]).get_name() == "wrench_sensor"


HOSTILE = {
    "law: sideways": "kernel.law: unknown 'sideways'; one of linear, force_aware, planned",
    "law: force_aware\n  method: pseudoinverse": "kernel.law: force_aware is a kernel law",
    "law: force_aware\n  period_s: 0.0": "kernel.period_s: the force-aware law re-anchors",
    "law: force_aware\n  integration: midpoint": "kernel.integration: the force-aware law",
    "law: force_aware\n  rate_rad_per_s: [0.0]": "kernel.rate_rad_per_s: the force-aware law's rate caps",
    "force_aware: {gain_rad2_per_s: -1.0}": "kernel.force_aware.gain_rad2_per_s",
    "force_aware: {gain_rad2_per_s: .nan}": "kernel.force_aware.gain_rad2_per_s",
    "force_aware: {comfortable_margin: 1.5}": "kernel.force_aware.comfortable_margin: must be in (0, 1]",
    "force_aware: {transition: 0.0}": "kernel.force_aware.transition",
    "force_aware: {softmin_sharpness: .inf}": "kernel.force_aware.softmin_sharpness",
    "force_aware: {step_rad: 1.0}": "kernel.force_aware.step_rad: must be at most 0.1 rad",
    "force_aware: {max_rate_change_rad_per_s2: -1.0}": "kernel.force_aware.max_rate_change_rad_per_s2",
    "force_aware: {max_rate_change_rad_per_s2: .nan}": "kernel.force_aware.max_rate_change_rad_per_s2",
    "force_aware: {surprise: 1.0}": "surprise",
}


@pytest.mark.parametrize("kernel", sorted(HOSTILE))
def test_hostile_force_aware_fields_are_one_line_errors(kernel):
    message = kernel_field_error(kernel)
    assert HOSTILE[kernel] in message, message


def test_the_cli_refuses_an_unknown_law_with_exit_2(tmp_path, capsys):
    path = tmp_path / "bad.yaml"
    path.write_text("duration_s: 0.1\nkernel: {law: newtonian, period_s: 0.05}\n")
    assert run_scenario.main([str(path), "--out", str(tmp_path / "out")]) == 2
    assert "kernel.law" in capsys.readouterr().err and not (tmp_path / "out").exists()


@pytest.mark.skipif(panda_urdf() is None, reason="example-robot-data (the Franka Panda URDF) is not installed")
def test_force_aware_on_an_arm_without_a_force_sensor_is_refused():
    text = (f"arm: {{model: '{panda_urdf()}', tool_frame: panda_hand_tcp, q0_rad: [0, -0.785, 0, -2.356, 0, 1.571, "
            "0.785]}\nkernel: {law: force_aware, period_s: 0.05, independent_joints: [panda_joint7]}\n"
            "servo: {force_feedforward: none}\n")  # fmt: skip
    with pytest.raises(ScenarioError, match=r"kernel\.law: force_aware reads the force sensor"):
        build_diagram(loads_scenario(text, source="panda.yaml"))


def test_the_comparison_script_writes_its_table(tmp_path, capsys):
    assert force_aware_push.main([str(SEVEN), "--out", str(tmp_path / "out")]) == 0
    rows = {r["method"]: r for r in json.loads((tmp_path / "out" / "comparison.json").read_text())}
    assert set(rows) == set(compare.METHODS)
    assert rows["force_aware"]["held"] and not rows["holding_still"]["held"]
    assert rows["force_aware"]["held_push_N"] >= 1.49 * rows["force_aware"]["static_limit_start_N"]
    assert rows["holding_still"]["held_push_N"] < 1.05 * rows["holding_still"]["static_limit_start_N"]
    assert (tmp_path / "out" / "force_aware_push.png").stat().st_size > 10_000
    assert "force_aware" in capsys.readouterr().out


def test_moving_under_a_fast_ramp_holds_what_holding_still_holds():
    # The 8-joint arm at the paper's start, a 0.6 s ramp to 92.5 % of the start's static limit along a
    # direction whose best posture is far stronger: an unlimited rate change (0 → 0.5 rad/s of joint3
    # at one anchor) saturated joint3 at 77 % of the limit; the default limit holds it, as holding still does.
    path = DIAGRAMS_DIR / "arm8_frontal_push.yaml"
    vector = sphere_directions(9)[3]
    case = envelope.ArmCase.load("8", path, [vector])
    peak = 0.925 * float(case.static.at_q0_N[0])
    extra = ("servo.force_feedforward=last_link",)
    fast = envelope.Settings(moving_ramp_s=None)  # the 0.6 s ramp for the force-aware trial too
    rate = peak / 0.6  # the push reaches the peak in 0.6 s
    for method in ("hold_still", "force_aware"):
        overrides = envelope.trial_overrides(case, method, vector, peak, fast, extra, rate_N_per_s=rate)
        stop = simulate(loads_scenario(case.text, source=case.path, overrides=overrides)).stats["stopped_early"]
        assert stop is None, (method, stop)
    unlimited = envelope.trial_overrides(case, "force_aware", vector, peak, fast,
                                         (*extra, "kernel.force_aware.max_rate_change_rad_per_s2=0.0"),
                                         rate_N_per_s=rate)  # fmt: skip
    stop = simulate(loads_scenario(case.text, source=case.path, overrides=unlimited)).stats["stopped_early"]
    assert stop and stop["criterion"] == "saturation" and "joint3" in stop["reason"], stop
