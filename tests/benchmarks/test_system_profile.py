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
