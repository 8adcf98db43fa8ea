"""The force task on Drake's contact physics (diagrams/contact_press.yaml, ideal hardware, the paper's
kernel self-motion running): the normal force settles to the desired, the tool keeps its orientation,
contact holds, and the sensor reads what the plant's ContactResults say."""

import numpy as np
import pytest

from kernel_drake.sim.builder import simulate
from kernel_drake.sim.scenario import ScenarioError, load_scenario, loads_scenario
from kernel_drake.systems.force_task import ForcePhase, TaskConfig
from tests.helpers import DIAGRAMS

PRESS = DIAGRAMS / "contact_press.yaml"


@pytest.fixture(scope="module")
def press():
    """The press scenario's run, the tool axis a_W and the normal force F_n = −a_W·f (ContactResults)."""
    scenario = load_scenario(PRESS)
    run = simulate(scenario)
    assert run.stats["stopped_early"] is None, run.stats["stopped_early"]
    a_W = np.asarray(scenario.contact.bodies[0].X_WB.rotation().matrix()[:, 2]) * -1.0
    force_W = run.extra_logs["contact_force_W"]
    return scenario, run, a_W, -force_W @ a_W


def _windows(scenario, run):
    """[(start, end, F_d)] of each hold's last 0.2 s, from the logged contact instant."""
    t_c = run.extra_logs["task"][-1, 0]
    assert 0.15 < t_c < 0.3, f"contact at {t_c} s (2 mm at 10 mm/s, sensed at 1 N)"
    windows, start = [], t_c
    for phase in scenario.task.phases:
        start += phase.ramp_s + phase.hold_s
        windows.append((start - 0.2, start, phase.force_N))
    return t_c, windows


def test_normal_force_settles_to_the_desired_within_one_percent(press):
    scenario, run, _, F_n = press
    _, windows = _windows(scenario, run)
    for start, end, F_d in windows:
        hold = (run.t_s >= start) & (run.t_s < end)
        error = np.abs(F_n[hold] - F_d).max() / F_d
        assert error <= 0.01, f"{F_d} N: largest error {100 * error:.3f} % in [{start:.2f}, {end:.2f}) s"


def test_step_settles_within_a_third_of_a_second_without_overshoot(press):
    scenario, run, _, F_n = press
    t_c, _ = _windows(scenario, run)
    t_step = t_c + scenario.task.step_times_s()[1]
    after = run.t_s >= t_step
    t, F = run.t_s[after], F_n[after]
    outside = np.flatnonzero(np.abs(F - 40.0) > 0.02 * 40.0)
    settling_s = t[outside[-1] + 1] - t_step if outside.size else 0.0
    assert settling_s <= 0.3, f"settling (2 % band) {settling_s:.3f} s after the step to 40 N"
    overshoot = max(F.max() - 40.0, 0.0) / 20.0  # of the step's height
    assert overshoot <= 0.10, f"overshoot {100 * overshoot:.1f} %"


def test_contact_holds_and_the_orientation_stays(press):
    scenario, run, _, F_n = press
    t_c, windows = _windows(scenario, run)
    pressing = (run.t_s >= t_c + 0.05) & (run.t_s < windows[-1][1])
    assert F_n[pressing].min() > 1.0, "contact lost while pressing"
    orientation = run.orientation_error_rad["measured"]
    assert orientation.max() <= 2e-3, f"orientation deviation {1e3 * orientation.max():.3f} mrad"
    assert np.ptp(run.q_rad[:, 6]) > 0.05, "the kernel self-motion runs (q7 moves)"


def test_sensor_reads_the_contact_results_within_one_percent(press):
    """The sensor (tare on) against the plant's ContactResults summed at the tool, in S, in the holds."""
    scenario, run, _, _ = press
    _, windows = _windows(scenario, run)
    truth = run.extra_logs["contact_wrench_S"]
    for start, end, F_d in windows:
        hold = (run.t_s >= start) & (run.t_s < end)
        error = np.linalg.norm(run.wrench_sensor[hold, 3:] - truth[hold, 3:], axis=1)
        relative = error / np.linalg.norm(truth[hold, 3:], axis=1)
        assert relative.max() <= 0.01, f"{F_d} N hold: sensor against contact {100 * relative.max():.3f} %"


def test_desired_force_profile():
    task = TaskConfig(approach_speed_m_per_s=0.01, phases=[ForcePhase(20, 0.1, 0.7), ForcePhase(40, 0.0, 0.7)])
    assert task.desired_force_N(-0.1) == 0.0
    assert task.desired_force_N(0.05) == pytest.approx(10.0)
    assert task.desired_force_N(0.5) == 20.0
    assert task.desired_force_N(0.8) == 40.0 and task.desired_force_N(5.0) == 40.0
    assert task.step_times_s() == pytest.approx([0.0, 0.8])


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ("task:\n  approach_speed_m_per_s: -0.01\n", "task.approach_speed_m_per_s"),
        ("task:\n  approach_speed_m_per_s: 0.01\n  phases: []\n", "task.phases"),
        ("task:\n  approach_speed_m_per_s: 0.01\n  phases: [{force_N: .nan}]\n", "task.phases[0].force_N"),
    ],
)
def test_bad_task_section_is_one_error_line(change, field):
    text = PRESS.read_text().split("\ntask:")[0] + "\n" + change
    with pytest.raises(ScenarioError) as caught:
        loads_scenario(text, source="press.yaml")
    message = str(caught.value)
    assert "\n" not in message and message.startswith(f"press.yaml: {field}"), message


def test_task_needs_a_contact_world():
    with pytest.raises(ScenarioError, match="task: a force task needs a contact world"):
        loads_scenario("task: {approach_speed_m_per_s: 0.01, phases: [{force_N: 10}]}\nkernel: {period_s: 0.01}")
