"""The press by each method in the same sensor and hardware (`task.method`, `kernel.law`): the paper's
kernel method, the force-aware kernel law, Cartesian impedance and parallel force/position control
(`kernel_drake.systems.contact_control`); short runs of diagrams/contact_press*.yaml (20 N only)."""

import numpy as np
import pytest

from kernel_drake.experiments.contact import contact_metrics, contact_profile, method_and_hardware
from kernel_drake.sim.builder import build_diagram, run_built
from kernel_drake.sim.scenario import ScenarioError, load_scenario, loads_scenario
from kernel_drake.systems.contact_control import CartesianForceController, rotation_vector
from tests.helpers import DIAGRAMS

# 20 N only: contact at ~0.2 s, a 0.1 s ramp, a 0.45 s hold (its last 0.2 s the steady-state window)
SHORT = ["duration_s=0.8", "task.phases=[{force_N: 20.0, ramp_s: 0.1, hold_s: 0.45}]"]
METHODS = {
    # scenario: (method name, steady-state bound %, overshoot bound %, tangential bound mm)
    "contact_press.yaml": ("kernel/linear/explicit", 1.0, 10.0, 0.2),
    "contact_press_force_aware.yaml": ("kernel/force_aware/explicit", 1.0, 10.0, 0.2),
    "contact_press_impedance.yaml": ("impedance", 1.0, 10.0, 0.2),
    "contact_press_parallel.yaml": ("parallel", 1.0, 10.0, 0.2),
}


def short_run(name: str, extra=()):
    scenario = load_scenario(DIAGRAMS / name, overrides=[*SHORT, *extra])
    diagram, handles = build_diagram(scenario)
    run = run_built(scenario, diagram, handles)
    assert run.stats["stopped_early"] is None, run.stats["stopped_early"]
    return scenario, handles, contact_metrics(scenario, contact_profile(run, scenario, handles.source, handles.arm))


@pytest.mark.parametrize("name", sorted(METHODS))
def test_each_method_presses_20_N_within_its_bound(name):
    method, ss_bound, over_bound, tangential_bound = METHODS[name]
    scenario, handles, row = short_run(name)
    assert method_and_hardware(scenario) == (method, "ideal")
    assert isinstance(handles.servo, CartesianForceController) == (scenario.task.method != "kernel")
    assert row["ss_error_pct"] <= ss_bound, f"{method}: steady-state error {row['ss_error_pct']:.3g} %"
    assert row["overshoot_pct"] <= over_bound, f"{method}: overshoot {row['overshoot_pct']:.3g} %"
    assert row["contact_losses"] == 0, f"{method}: lost contact {row['contact_losses']} times"
    assert row["tangential_mm"] <= tangential_bound, f"{method}: tangential {row['tangential_mm']:.3g} mm"
    assert row["sensor_vs_contact_pct"] <= 1.0, f"{method}: sensor vs contact {row['sensor_vs_contact_pct']:.3g} %"


def test_the_integral_term_removes_the_impedance_springs_offset():
    """Without the integral the Cartesian spring held at the set-point takes K_t·x of the feedforward (x the
    tip's travel past the set-point, of the order of the plate's compression F/k = 0.2 mm at 20 N; measured
    0.99 % of 20 N with K_t = 2000 N/m); with it the error is gone (measured 0.0002 %)."""
    _, _, without = short_run("contact_press_impedance.yaml", ["task.cartesian.force_integral_gain_per_s=0"])
    _, _, with_integral = short_run("contact_press_impedance.yaml")
    assert 0.5 < without["ss_error_pct"] < 4.0, f"no integral: {without['ss_error_pct']:.3g} %"
    assert with_integral["ss_error_pct"] < 0.1 * without["ss_error_pct"], with_integral["ss_error_pct"]


def test_rotation_vector_is_the_angle_axis():
    c, s = np.cos(0.3), np.sin(0.3)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    assert np.allclose(rotation_vector(R), [0.0, 0.0, 0.3], atol=1e-12)


@pytest.mark.parametrize(
    ("old", "new", "field", "reason"),
    [
        ("method: impedance", "method: impedence", "task.method", "did you mean 'impedance'"),
        ("stiffness_N_per_m: 2000.0", "stiffness_N_per_m: -2000.0", "task.cartesian.stiffness_N_per_m", "positive"),
        (
            "force_integral_gain_per_s: 20.0",
            "force_integral_gain_per_s: .nan",
            "task.cartesian.force_integral_gain_per_s",
            "finite",
        ),
        ("  anchor: planned", "  anchor: planned\n  law: force_aware", "task.method", "holds the posture"),
        ("  method: impedance", "  method: impedance\n  known_push: true", "task.known_push", "no pushes"),
        ("  method: impedance", "  method: impedance\n  tare_s: -0.1", "task.tare_s", "must not be negative"),
    ],
)
def test_bad_method_sections_are_one_error_line(old, new, field, reason):
    text = (DIAGRAMS / "contact_press_impedance.yaml").read_text().replace(old, new, 1)
    with pytest.raises(ScenarioError) as caught:
        loads_scenario(text, source="impedance.yaml")
    message = str(caught.value)
    assert "\n" not in message and message.startswith(f"impedance.yaml: {field}"), message
    assert reason in message, message


@pytest.mark.parametrize("name", ["contact_press_pushed_parallel.yaml"])  # impedance alike (docs/contact.md)
def test_conventional_methods_press_while_pushed_with_the_known_push(name):
    """The push (rising over 0.4–0.6 s) taken out of the reading: the contact force at the desired."""
    overrides = ["duration_s=1.0", "task.phases=[{force_N: 20.0, ramp_s: 0.1, hold_s: 0.7}]"]
    scenario = load_scenario(DIAGRAMS / name, overrides=overrides)
    diagram, handles = build_diagram(scenario)
    run = run_built(scenario, diagram, handles)
    profile = contact_profile(run, scenario, handles.source, handles.arm)
    window = run.t_s >= 0.8
    error = np.abs(profile["force_N"][window] - 20.0).max() / 20.0
    assert error <= 0.01, f"{scenario.task.method}: contact force within {100 * error:.3g} % of 20 N under the push"


def test_the_tare_takes_the_realistic_sensors_bias_off():
    """Realistic hardware: the sensor's gravity tare takes the masses beyond it from the model, so the
    model error and the payload leave a bias (the 50 ms means of sensor and contact 0.84 % apart at
    20 N without a tare); zeroed over the approach's first 0.1 s (`task.tare_s`) they are within 1 %
    (measured 0.45 % over the full press; the instantaneous noise, 1.3 %, stays)."""
    name = "contact_press_realistic.yaml"
    _, _, tared = short_run(name)
    _, _, raw = short_run(name, ["task.tare_s=0"])
    assert tared["sensor_vs_contact_lowpass_pct"] <= 1.0, tared["sensor_vs_contact_lowpass_pct"]
    assert tared["sensor_vs_contact_lowpass_pct"] < 0.8 * raw["sensor_vs_contact_lowpass_pct"], (tared, raw)
    assert tared["ss_error_pct"] <= 3.0, tared["ss_error_pct"]


def test_press_on_hydroelastic_contact_senses_the_contact_within_one_percent():
    """diagrams/contact_press_hydroelastic.yaml (a compliant plate and tip, SAP): the sensor against the
    contact results in the hold's end window within 1 % (measured 0.037 % over the full press) and
    the force at the desired (0.41 %)."""
    scenario, _, row = short_run("contact_press_hydroelastic.yaml")
    assert scenario.plant.contact_model == "hydroelastic_with_fallback"
    assert row["sensor_vs_contact_pct"] <= 1.0, row["sensor_vs_contact_pct"]
    assert row["ss_error_pct"] <= 1.0 and row["contact_losses"] == 0, row
