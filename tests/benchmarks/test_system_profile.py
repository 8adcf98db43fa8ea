"""The per-system profile (`benchmarks.system_profile`): its rows, on a short pushed run (no timing asserted)."""

import pytest

from benchmarks.report import system_profile_section
from benchmarks.system_profile import system_profile
from kernel_drake.experiments import paper
from kernel_drake.sim.scenario import load_scenario


@pytest.fixture(scope="module")
def profile():
    scenario = load_scenario(paper.scenario_path("paper_frontal_push"))
    scenario.duration_s = 0.1
    scenario.pushes[0].start_s = 0.02
    return system_profile(scenario, reps=1)


def test_every_part_has_a_row_and_the_rows_sum_to_the_instrumented_run(profile):
    rows = {row["part"]: row for row in profile["rows"]}
    timers = {part for part, row in rows.items() if row["how"] == "timer"}
    assert {"force_sensor._sample", "pushes._calc_spatial_forces"} <= timers
    # The saturation flags come from the logged law after the run: no Python call for them during it.
    assert "servo.saturated._calc_saturated" not in timers
    assert not any(part.startswith("servo._calc_tau_model") for part in timers), "the sensor feeds forward"
    # One sample per servo period (1 ms), two push evaluations per RK2 step.
    assert rows["force_sensor._sample"]["calls_per_sim_s"] == pytest.approx(1000, rel=0.01)
    assert rows["pushes._calc_spatial_forces"]["calls_per_sim_s"] == pytest.approx(2000, rel=0.01)
    assert sum(1 for row in rows.values() if row["how"] == "removal") == 4
    assert sum(row["s_per_run"] for row in rows.values()) == pytest.approx(profile["instrumented_s"], rel=1e-9)
    assert profile["sum_over_whole"] == pytest.approx(profile["instrumented_s"] / profile["whole_s"])


def test_the_report_section_lists_every_row(profile):
    text = system_profile_section([profile])
    assert "## Per-system profile" in text and "### paper_frontal_push" in text
    for row in profile["rows"]:
        assert row["part"] in text


def test_the_minimal_sample_reads_the_raw_reaction_and_feeds_nothing_forward(profile):
    from benchmarks.system_profile import (
        EXTRA_LEAVES,
        MinimalSampleSensor,
        _leaf_count,
        _with_extra_leaves,
        _with_minimal_sample,
    )
    from kernel_drake.sim.builder import build_diagram, make_simulator

    scenario = load_scenario(paper.scenario_path("paper_frontal_push"))
    diagram, handles = _with_minimal_sample(scenario)
    sensor = handles.sensor
    assert type(sensor) is MinimalSampleSensor
    simulator = make_simulator(scenario, diagram, handles)
    simulator.Initialize()
    context = sensor.GetMyContextFromRoot(simulator.get_context())
    # The weld's reaction on the tool side at t = 0 (true_wrench = −F_C − G_S: its tared reading).
    reaction = -(sensor.true_wrench(context) + sensor.weight_S(handles.q0))
    simulator.AdvanceTo(0.5 * scenario.sensor.period_s)  # the sample at t = 0
    # The minimal sample reads it as it is (no tare, no filter, no sign change) and writes no −J_Sᵀ F.
    assert abs(reaction).max() > 1.0
    assert sensor.GetOutputPort("wrench_sensor").Eval(context) == pytest.approx(reaction, abs=1e-12)
    assert not sensor.GetOutputPort("tau_feedforward").Eval(context).any()
    full = _leaf_count(build_diagram(scenario)[0])
    assert profile["leaves"] == full and _leaf_count(_with_extra_leaves(scenario)[0]) == full + EXTRA_LEAVES
    assert {"sensor_beyond_minimal_s", "with_minimal_sample_s", "per_leaf_s"} <= profile.keys()
