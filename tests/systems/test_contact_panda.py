"""The press and the slide on a third-party arm, the Franka Panda (diagrams/contact_press_panda.yaml,
contact_slide_panda.yaml; example-robot-data, skipped without it): the start from rest
(`task.start_ramp_s`) against the rate step that the sensor reads as contact in the air; the press's
goals on its 20 N phase; the slide; `kernel-drake contact` skips a shipped scenario whose model
package is not installed."""

import numpy as np
import pytest

from kernel_drake.apps import contact as contact_app
from kernel_drake.experiments.contact import contact_metrics, contact_profile
from kernel_drake.robot.model_file import ArmModelError
from kernel_drake.sim.builder import build_diagram, run_built
from kernel_drake.sim.scenario import load_scenario, loads_scenario
from tests.helpers import DIAGRAMS, panda_urdf

needs_panda = pytest.mark.skipif(
    panda_urdf() is None, reason="example-robot-data (the Franka Panda URDF) is not installed"
)


def run_panda(name: str, overrides=()):
    scenario = load_scenario(DIAGRAMS / name, overrides=list(overrides))
    diagram, handles = build_diagram(scenario)
    run = run_built(scenario, diagram, handles)
    assert run.stats["stopped_early"] is None, run.stats["stopped_early"]
    profile = contact_profile(run, scenario, handles.source, handles.arm)
    return run, profile, contact_metrics(scenario, profile)


@needs_panda
def test_a_rate_step_at_the_start_reads_as_contact_in_the_air_and_a_start_from_rest_does_not():
    """The sensor reads the inertia of the bodies beyond it while the servo follows a step of the
    commanded rates; ramped over 0.2 s the reading stays within a tenth of the contact threshold and
    the contact instant is the plate's."""
    stepped, stepped_profile, _ = run_panda("contact_press_panda.yaml", ["duration_s=0.05", "task.start_ramp_s=0"])
    assert 0 <= stepped_profile["t_c_s"] <= 0.02, "contact sensed at the first anchors"
    assert np.abs(stepped_profile["force_N"]).max() == 0, "while the tip is in the air"
    assert np.linalg.norm(stepped.wrench_sensor[:, 3:], axis=1).max() > 2.0
    ramped, profile, _ = run_panda("contact_press_panda.yaml", ["duration_s=0.35"])
    before = ramped.t_s < 0.25  # the tip 2 mm from the plate at 10 mm/s: no contact before 0.2 s
    assert np.linalg.norm(ramped.wrench_sensor[before, 3:], axis=1).max() < 0.6
    assert 0.25 < profile["t_c_s"] < 0.35
    i = np.searchsorted(ramped.t_s, profile["t_c_s"])
    assert profile["force_N"][i] > 0, "sensed when the tip touches"


@needs_panda
def test_the_panda_presses_20_N_within_the_goals():
    """The first phase only (20 N: a 0.1 s ramp, a 0.7 s hold): ss error <= 1 %, overshoot <= 10 %,
    settling <= 0.3 s, the sensor within 1 % of the contact results."""
    overrides = ["duration_s=1.12", "task.phases=[{force_N: 20.0, ramp_s: 0.1, hold_s: 0.7}]"]
    _, _, row = run_panda("contact_press_panda.yaml", overrides)
    assert row["ss_error_pct"] <= 1.0 and row["overshoot_pct"] <= 10.0, row
    assert row["settling_s"] <= 0.3 and row["contact_losses"] == 0, row
    assert row["sensor_vs_contact_pct"] <= 1.0 and row["orientation_mrad"] <= 2.0, row


@needs_panda
def test_the_panda_slides_50_mm_within_the_goals():
    """The whole slide (6.4 s; a shorter one is mostly its speed ramps): RMS force error <= 5 %, path
    error <= 0.5 mm."""
    _, _, row = run_panda("contact_slide_panda.yaml")
    assert row["force_rms_pct"] <= 5.0 and row["tangential_mm"] <= 0.5, row
    assert row["contact_losses"] == 0, row


def test_a_shipped_scenario_without_its_model_package_is_skipped_with_a_line(tmp_path):
    text = (DIAGRAMS / "contact_press.yaml").read_text()
    text = text.replace("name: contact_press\n", "name: contact_press_elsewhere\narm:\n"
                        "  model: package://no-such-package/robots/arm.urdf\n")  # fmt: skip
    path = tmp_path / "contact_press_elsewhere.yaml"
    path.write_text(text)
    scenario = loads_scenario(text, source=str(path))
    reason = contact_app.missing_model(scenario)
    assert reason is not None and "no-such-package" in reason
    assert contact_app.missing_model(load_scenario(DIAGRAMS / "contact_press.yaml")) is None
    lines = []
    assert contact_app._installed([(path, scenario)], shipped=True, log=lines.append) == []
    assert lines == [f"skipped contact_press_elsewhere.yaml: {reason}"]
    with pytest.raises(ArmModelError, match=r"contact_press_elsewhere\.yaml: arm\.model: .*no-such-package"):
        contact_app._installed([(path, scenario)], shipped=False, log=lines.append)
