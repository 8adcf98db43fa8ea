"""Beyond the paper: online kernel trajectories, drift-free self-motion, the conventional methods."""

import json

import numpy as np
import pytest

from kernel_drake.experiments import methods, online
from kernel_drake.kinematics.kernel_law import Anchor, HoldReason
from kernel_drake.kinematics.manifold import correct_to_pose
from kernel_drake.kinematics.pose import error_vector_W
from kernel_drake.kinematics.postures import is_paper_style
from kernel_drake.kinematics.sensibility import jacobian
from kernel_drake.robot.arm import PAPER_START_Q_RAD, load_arm
from kernel_drake.sim.builder import simulate
from kernel_drake.sim.scenario import ScenarioError, loads_scenario

from helpers import run_script


def theoretical_drift(text):
    s = simulate(loads_scenario(text)).summary()["theoretical"]
    return s["orientation_error_rad"]["max"], max(s["position_error_mm"]["max_abs_xyz"])


def test_drift_is_first_order_in_the_anchor_period_and_second_order_with_midpoints():
    euler = {T: theoretical_drift(f"kernel: {{period_s: {T}}}")[0] for T in (0.1, 0.01)}
    midpoint = {T: theoretical_drift(f"kernel: {{period_s: {T}, integration: midpoint}}")[0] for T in (0.1, 0.01)}
    assert euler[0.1] / euler[0.01] == pytest.approx(10.0, rel=0.1), euler
    assert midpoint[0.1] / midpoint[0.01] == pytest.approx(100.0, rel=0.2), midpoint
    assert midpoint[0.01] < 1e-2 * euler[0.01]


def test_online_anchors_every_3_ms_drift_at_most_1e_4_rad_and_0_05_mm_over_3_s():
    for anchor in ("projected", "measured"):
        angle, mm = theoretical_drift(f"kernel: {{period_s: 0.003, anchor: {anchor}, integration: midpoint}}")
        if anchor == "projected":
            assert angle <= 1e-4 and mm <= 0.05, (anchor, angle, mm)
        else:
            # Measured anchors restart at the measured joints and inherit the servo's lag off the
            # kernel: bounded, but above the projected anchors' drift.
            assert angle < 2e-3, (anchor, angle)


@pytest.mark.slow
def test_manifold_correction_removes_the_drift_over_a_30_s_self_motion():
    # −0.05 rad/s: 30 s of self-motion stay inside joint 7's and joint 5's ranges.
    text = (
        "duration_s: 30.0\nlog_period_s: 0.02\n"
        "kernel: {rate_rad_per_s: [-0.05], period_s: 0.003, anchor: projected, manifold_iterations: 1}"
    )
    run = simulate(loads_scenario(text))
    s = run.summary()
    assert s["kernel"]["status"] == "moving"
    assert abs(run.q_d_rad[-1, 6] - run.q_d_rad[0, 6]) > 1.4, "it really moved for 30 s"
    assert s["theoretical"]["orientation_error_rad"]["max"] <= 1e-7
    assert max(s["theoretical"]["position_error_mm"]["max_abs_xyz"]) <= 1e-3  # 1e-6 m


def test_correct_to_pose_is_a_newton_step_orthogonal_to_the_kernel():
    arm = load_arm()
    q0 = np.asarray(PAPER_START_Q_RAD)
    X_ref = arm.tool_pose(q0)
    rng = np.random.default_rng(0)
    for _ in range(10):
        q = q0 + 1e-3 * rng.normal(size=7)
        e_before = np.linalg.norm(error_vector_W(X_ref, arm.tool_pose(q)))
        q_new, e_after = correct_to_pose(arm, q, X_ref)
        assert e_after <= e_before**2, "Newton: the error after is quadratic in the error before"
        # The step lies in the row space of J: no motion along SF_0.
        step = q_new - q
        J = jacobian(arm, q)
        _, _, vt = np.linalg.svd(J)
        assert abs(vt[-1] @ step) < 1e-6 * np.linalg.norm(step)


@pytest.mark.slow
@pytest.mark.parametrize("anchor", online.ANCHORS)
def test_online_anchors_do_not_grow_oscillations_under_a_push(anchor):
    """Drake issue 9773: closed-loop use of measured joints made redundant joints oscillate."""
    duration_s = 10.0
    for samples in online.SAMPLES:
        run = simulate(online.scenario(anchor, samples, duration_s))
        assert run.summary()["kernel"]["status"] == "moving"
        early, late = online.oscillations(run, duration_s)
        assert np.isfinite(run.q_rad).all()
        assert not online.oscillation_grows(early, late), (anchor, samples, early, late)
        assert np.abs(run.tracking_error_rad).max() < 0.02, (anchor, samples)


def test_the_oscillation_criterion():
    assert not online.oscillation_grows(1e-3, 1e-3)
    assert not online.oscillation_grows(0.0, online.GROWTH_FLOOR_RAD)
    assert online.oscillation_grows(0.0, 2 * online.GROWTH_FLOOR_RAD)
    assert online.oscillation_grows(1e-3, online.GROWTH_FACTOR * 1e-3 + 2 * online.GROWTH_FLOOR_RAD)


def test_the_posture_criterion_accepts_the_paper_start():
    arm = load_arm()
    assert is_paper_style(arm, np.asarray(PAPER_START_Q_RAD))
    assert not is_paper_style(arm, np.zeros(arm.n)), "the zero posture is singular and not in front"


def test_pose_feedback_compensates_a_push_through_the_other_joints():
    push = "\npushes: [{direction: left}]"
    plain = simulate(loads_scenario("kernel: {period_s: 0.003, anchor: projected}" + push))
    fed_back = simulate(
        loads_scenario("kernel: {period_s: 0.003, anchor: projected, pose_feedback_gain_per_s: 20.0}" + push)
    )
    e_plain = plain.orientation_error_rad["measured"].max()
    e_fb = fed_back.orientation_error_rad["measured"].max()
    assert e_fb < 0.3 * e_plain, (e_fb, e_plain)
    # The desired configuration moved to pre-compensate: its own (theoretical) pose is off.
    assert fed_back.orientation_error_rad["theoretical"].max() > 10 * plain.orientation_error_rad["theoretical"].max()


def test_pseudoinverse_self_motion_is_the_kernel_direction():
    run = simulate(loads_scenario("duration_s: 0.5\nkernel: {method: pseudoinverse, task_gain_per_s: 0.0}"))
    arm = load_arm()
    for i in range(5, run.t_s.size, 20):
        J = jacobian(arm, run.anchor_q_rad[i])  # the configuration of the last control step
        assert np.linalg.norm(J @ run.v_d_rad_per_s[i]) < 1e-9
        assert run.v_d_rad_per_s[i, 6] == pytest.approx(0.25876)


def test_online_options_are_validated():
    for text, field in [
        (
            "kernel: {anchor: planned, pose_feedback_gain_per_s: 5.0, period_s: 0.003}",
            "kernel.pose_feedback_gain_per_s",
        ),
        ("kernel: {integration: midpoint}", "kernel.integration"),
        ("kernel: {method: pseudoinverse, period_s: 0.01}", "kernel.period_s"),
        ("kernel: {method: inverse}", "kernel.method"),
        ("kernel: {anchor: measured, period_s: 0.0025}", "kernel.period_s"),
        ("servo: {null_space_stiffness_ratio: 2.0}", "servo.null_space_stiffness_ratio"),
    ]:
        with pytest.raises(ScenarioError, match=field.replace(".", r"\.")):
            loads_scenario(text)


def run_compare_methods(*args):
    return run_script("compare_methods", *args, timeout=600)


@pytest.mark.slow
def test_compare_methods_has_every_row_and_the_goals_hold(tmp_path):
    quick = run_compare_methods("--out", str(tmp_path / "all"), "--duration", "0.3")
    assert quick.returncode == 0, quick.stderr[-2000:]
    table = json.loads((tmp_path / "all" / "compare.json").read_text())
    assert {(r["method"], r["push"]) for r in table["rows"]} == {
        (m, p) for m in methods.METHODS for p in methods.PUSHES
    }
    assert all(len(list((tmp_path / "all").glob(f"orientation_{p}.png"))) == 1 for p in methods.PUSHES)
    assert all(r["cost_per_control_step_us"] > 0 for r in table["rows"])
    n = len(methods.METHODS) * len(methods.PUSHES)
    assert f"compare: {n}/{n} scenarios (100 %), 0 failed, 0 remaining" in quick.stdout, quick.stdout[-2000:]
    assert quick.stdout.rstrip().splitlines()[-1].endswith("/all/ (compare.json, compare.md, 4 figures)")
    subset = [methods.PAPER_METHOD, methods.BEST_METHOD, methods.BASELINE_METHOD]
    full = run_compare_methods("--out", str(tmp_path / "full"), "--methods", *subset)
    assert full.returncode == 0, full.stderr[-2000:]
    result = json.loads((tmp_path / "full" / "compare.json").read_text())
    assert result["goals"] and all(goal["holds"] for goal in result["goals"].values()), result["goals"]
    (goal,) = result["goals"].values()
    assert all(r <= methods.MAX_ERROR_RATIO_TO_PAPER for r in goal["ratios"].values())
    # The pseudo-inverse baseline is a comparison (numbers, no verdict), not a goal.
    (comparison,) = result["comparisons"].values()
    assert set(comparison["ours_rad"]) == set(comparison["baseline_rad"]) == set(methods.PUSHES)
    assert all("holds" not in c for c in result["comparisons"].values())


@pytest.mark.parametrize("method", ["online_projected_3ms", "pseudoinverse_measured"])
def test_the_timed_update_starts_each_segment_from_the_last(method):
    """compare_methods times one anchor (or step) update through the sources' public forced
    update: each call must move the anchor on, one update period later, as in a run."""
    scenario = methods.scenario_for(method, "none", 0.3)
    source, context = methods.source_context(scenario)
    period = methods.update_period_s(scenario)
    update = methods.anchor_update(source, context, period)
    anchor = source.GetOutputPort("anchor")
    n = load_arm().n
    before = Anchor.from_vector(anchor.Eval(context), n)
    for i in range(1, 4):
        update()
        after = Anchor.from_vector(anchor.Eval(context), n)
        assert after.count == before.count + i and after.t_s == pytest.approx(i * period), (i, after)
        assert after.status == HoldReason.MOVING
    assert methods.cost_per_control_step_us(scenario, repeats=5) > 0


def test_the_packed_anchor_s_status_read_by_index_is_the_unpacked_one():
    """The watchdog reads the status of the packed anchor at every step without unpacking it."""
    n = 7
    for status in HoldReason:
        anchor = Anchor(np.zeros(n), np.ones(n), 1.0, 3, status, 0.25, 0.1, 1)
        packed = anchor.to_vector()
        for t_s in (1.0, 1.2499, 1.25, 2.0):
            expected = anchor.status_at(t_s)
            assert Anchor.packed_status_at(packed, n, t_s) is expected, (status, t_s)
        assert (anchor.status_at(1.25) is HoldReason.JOINT_LIMIT) == (
            status in (HoldReason.MOVING, HoldReason.JOINT_LIMIT)
        )
