"""Singularities, limits, saturation, sensor faults, blow-ups: handled, tested, reported."""

import json

import numpy as np
import pytest

from kernel_drake.outputs import OutputError, write_file
from kernel_drake.sim.builder import simulate
from kernel_drake.sim.scenario import load_scenario, loads_scenario

from helpers import ROOT, run_script

HOLD_PUSH = "pushes: [{direction: left, peak_N: 10.0, start_s: 0.2, rise_s: 0.2, hold_s: 1.0, fall_s: 0.2}]\n"
STILL = "duration_s: 2.5\nkernel: {rate_rad_per_s: [0.0]}\nservo: {force_feedforward: last_link}\n"


def at(run, t):
    return np.searchsorted(run.t_s, t)


def tool_offset_mm(run):
    return np.linalg.norm(run.position_error_m["measured"], axis=1) * 1e3


@pytest.fixture(scope="module")
def healthy():
    return simulate(loads_scenario(STILL + HOLD_PUSH))


def test_healthy_sensor_feedforward_holds_the_push(healthy):
    assert tool_offset_mm(healthy)[at(healthy, 0.9)] < 0.01
    assert np.linalg.norm(healthy.wrench_sensor[at(healthy, 0.9), 3:]) == pytest.approx(10.0, rel=0.02)


def test_stuck_reading_keeps_compensating_a_push_that_has_ended(healthy):
    run = simulate(loads_scenario(STILL + HOLD_PUSH + "sensor: {fault: stuck, fault_window_s: [1.0, 2.5]}"))
    assert np.linalg.norm(run.wrench_sensor[at(run, 2.0), 3:]) == pytest.approx(10.0, rel=0.02), "frozen at 10 N"
    assert np.linalg.norm(run.push_W_N[at(run, 2.0)]) == 0.0
    assert tool_offset_mm(run)[at(run, 2.4)] > 1.0 > 100 * tool_offset_mm(healthy)[at(healthy, 2.4)]


def test_dropout_removes_the_feedforward_while_it_lasts(healthy):
    run = simulate(loads_scenario(STILL + HOLD_PUSH + "sensor: {fault: dropout, fault_window_s: [0.6, 1.2]}"))
    assert np.all(run.wrench_sensor[at(run, 0.61) : at(run, 1.19)] == 0.0)
    no_feedforward = simulate(loads_scenario(STILL.replace("last_link", "none") + HOLD_PUSH))
    # During the dropout the tool deflects as without feedforward; after it, it is held again.
    assert tool_offset_mm(run)[at(run, 1.0)] == pytest.approx(tool_offset_mm(no_feedforward)[at(run, 1.0)], rel=0.05)
    assert tool_offset_mm(run)[at(run, 1.38)] < 0.1 * tool_offset_mm(run)[at(run, 1.0)]


def test_out_of_range_reading_saturates_and_under_compensates(healthy):
    run = simulate(loads_scenario(STILL + HOLD_PUSH + "sensor: {range: [10, 10, 10, 5, 5, 5]}"))
    assert np.abs(run.wrench_sensor[:, 3:]).max() <= 5.0 + 1e-12
    assert tool_offset_mm(run)[at(run, 0.9)] > 10 * tool_offset_mm(healthy)[at(healthy, 0.9)]


def test_bias_is_fed_forward_as_a_phantom_push():
    run = simulate(loads_scenario(STILL + "sensor: {bias: [0, 0, 0, 2.0, 0, 0]}"))
    assert run.wrench_sensor[-1, 3] == pytest.approx(2.0, abs=0.01)
    assert tool_offset_mm(run)[-1] > 0.05, "the servo pushes against a force that is not there"


def test_noise_is_seeded_and_filtered():
    text = STILL.replace("duration_s: 2.5", "duration_s: 0.5") + (
        "sensor: {noise_std: [0.01, 0.01, 0.01, 0.1, 0.1, 0.1], cutoff_hz: 200.0}\n"
    )
    a = simulate(loads_scenario(text + "random_seed: 1"))
    b = simulate(loads_scenario(text + "random_seed: 1"))
    c = simulate(loads_scenario(text + "random_seed: 2"))
    assert np.array_equal(a.wrench_sensor, b.wrench_sensor) and np.array_equal(a.q_rad, b.q_rad)
    assert not np.array_equal(a.wrench_sensor, c.wrench_sensor)
    # First-order low-pass at 200 Hz sampled at 1 kHz passes a fraction α/(2 − α) of white noise's variance.
    alpha = 1 - np.exp(-2 * np.pi * 200 * 0.001)
    expected = 0.1 * np.sqrt(alpha / (2 - alpha))
    assert a.wrench_sensor[20:, 3:].std(axis=0) == pytest.approx(np.full(3, expected), rel=0.25)


@pytest.mark.parametrize("direction,peak", [("frontal", 100.0), ("frontal", 60.0), ("left", 60.0), ("left", 0.0)])
@pytest.mark.parametrize("anchor", ["measured", "projected"])
def test_the_singular_scenario_is_detected_before_the_solver_fails(direction, peak, anchor):
    scenario = load_scenario(ROOT / "diagrams" / "singular_push.yaml")
    scenario.kernel.anchor = anchor
    scenario.pushes[0].direction, scenario.pushes[0].peak_N = direction, peak
    run = simulate(scenario)
    s = run.summary()
    assert s["stats"]["stopped_early"] is None
    assert s["kernel"]["status"].startswith("held"), s["kernel"]["status"]
    assert s["kernel"]["held_from_s"] is not None and s["kernel"]["held_from_s"] < 2.0
    # Held before the kernel degenerates: σ_min stayed well away from 0 and the dimension at 1.
    assert s["kernel"]["min_singular_value"] > 0.04
    assert s["kernel"]["kernel_dimensions"] == [1]
    held = run.t_s > s["kernel"]["held_from_s"] + 0.01
    assert np.all(run.v_d_rad_per_s[held] == 0.0), "the self-motion has stopped"
    assert np.isfinite(run.q_rad).all()


def test_a_push_the_arm_cannot_hold_saturates_and_is_reported():
    run = simulate(load_scenario(ROOT / "diagrams" / "singular_push.yaml"))
    s = run.summary()
    assert s["torque_Nm"]["saturated"]
    limits = np.array([40, 40, 25, 8, 8, 5, 5], float)
    assert np.all(np.abs(run.tau_Nm) <= limits + 1e-9)


def test_self_motion_stops_short_of_a_joint_limit():
    # At the calibrated rate q5 reaches its lower limit (-2.094 rad) after about 4.4 s.
    run = simulate(loads_scenario("duration_s: 6.0\nlog_period_s: 0.01\nkernel: {period_s: 0.1}"))
    s = run.summary()
    assert s["kernel"]["status"] == "stopped short of a joint position limit"
    assert 3.5 < s["kernel"]["held_from_s"] < 5.5
    lower = np.array([-2.967, -2.094, -2.356, -4.712, -2.094, -6.283, -2.094])
    assert run.q_d_rad[:, 4].min() >= lower[4] + 0.05 - 1e-9
    assert np.all(run.v_d_rad_per_s[-10:] == 0.0)


def test_a_kernel_rate_over_the_velocity_limits_holds_from_the_start():
    run = simulate(loads_scenario("duration_s: 0.3\nkernel: {rate_rad_per_s: [8.0]}"))
    s = run.summary()
    assert s["kernel"]["status"] == "held: the kernel direction exceeds a joint velocity limit"
    assert np.abs(run.q_rad - run.q_rad[0]).max() < 1e-6


def test_a_blow_up_stops_the_run_keeps_the_logs_and_exits_3(tmp_path):
    scenario = tmp_path / "unstable.yaml"
    scenario.write_text("duration_s: 1.0\nservo: {period_s: 0.0, bandwidth_rad_per_s: 5000.0}\n")
    out = tmp_path / "out"
    result = run_script("run_scenario", scenario, "--out", out)
    assert result.returncode == 3, result.stderr
    assert "blew up" in result.stderr and "Traceback" not in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
    summary = json.loads((out / "summary.json").read_text())
    stop = summary["stats"]["stopped_early"]
    assert 0 < stop["at_s"] < 1.0
    logs = np.load(out / "logs.npz")
    assert logs["t_s"][-1] <= stop["at_s"] and np.isfinite(logs["q_rad"]).all()


def test_files_are_written_atomically(tmp_path):
    target = tmp_path / "summary.json"
    target.write_text("old")

    def failing(path):
        path.write_text("half")
        raise OSError("disk full")

    with pytest.raises(OutputError, match="disk full"):
        write_file(target, failing)
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["summary.json"], "no temporary file left behind"


def test_a_deviation_tolerance_stops_a_yielding_arm_but_not_the_kernel_drift():
    """stop.max_deviation_*: measured against theoretical (the envelope's "held" criterion)."""
    push = "pushes: [{direction: left, peak_N: 20.0, start_s: 0.1}]\n"
    yielding = simulate(loads_scenario("duration_s: 2.0\nkernel: {rate_rad_per_s: [0.0]}\n"
                                       "stop: {max_deviation_rad: 0.003}\n" + push))  # fmt: skip
    stop = yielding.stats["stopped_early"]
    assert stop["criterion"] == "orientation_deviation" and 0.1 < stop["at_s"] < 1.0
    assert yielding.deviation()[0][-1] == pytest.approx(0.003, rel=0.1), "stopped as it crossed the tolerance"
    drifting = simulate(loads_scenario("duration_s: 2.0\nstop: {max_deviation_rad: 0.003, max_deviation_m: 0.001}\n"))
    assert drifting.stats["stopped_early"] is None
    assert drifting.orientation_error_rad["theoretical"].max() > 0.05, "the drift itself is no deviation"
