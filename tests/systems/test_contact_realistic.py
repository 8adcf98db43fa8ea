"""The realistic press's two corrections, on short runs of diagrams/contact_press_realistic.yaml with
one part of the hardware profile at a time: the servo's friction feedforward (`servo.friction_feedforward`)
against the drag of the kernel self-motion through the joints' Coulomb friction, and the loss-of-force
rule's persistence and arming (`task.loss_persistence_s`, `task.loss_armed_fraction`) against the bounce
of the first impact; and the force guard (`task.force_guard_N`) of diagrams/contact_layers_realistic.yaml
at the crossing into the stiff layer."""

import numpy as np
import pytest

from kernel_drake.sim.builder import build_diagram, run_built, simulate
from kernel_drake.sim.scenario import ScenarioError, as_dict, load_scenario
from tests.helpers import DIAGRAMS

PRESS = DIAGRAMS / "contact_press_realistic.yaml"
LAYERS = DIAGRAMS / "contact_layers_realistic.yaml"


def test_friction_feedforward_takes_out_the_friction_drag_before_contact():
    """Friction alone (`hardware.only=[friction]`): the self-motion drags the joints through their
    Coulomb friction and the orientation drifts before the tip touches (measured: 2.8 mrad by the
    contact at 0.22 s); the servo's model of the friction fed forward at the desired rates takes it
    out (measured: 0.20 mrad)."""
    drift = {}
    for on in (False, True):
        scenario = load_scenario(PRESS, overrides=["duration_s=0.25", "hardware.only=[friction]",
                                                   f"servo.friction_feedforward={str(on).lower()}"])  # fmt: skip
        run = simulate(scenario)
        assert run.stats["stopped_early"] is None, run.stats["stopped_early"]
        drift[on] = float(np.max(run.orientation_error_rad["measured"]))
    assert drift[False] > 2e-3, f"the friction drag this corrects: {1e3 * drift[False]:.3f} mrad"
    assert drift[True] < 0.5e-3 and drift[True] < drift[False] / 5, drift


def test_friction_feedforward_is_the_plants_friction_law_in_the_servo():
    """The servo gets the plant friction's law (one C++ SymbolicVectorSystem, negated: a Gain, or
    the sampled law's matrix) only when asked, and the option off leaves a scenario's summary (its
    study key) as it was."""
    scenario = load_scenario(PRESS)  # the realistic contact scenarios set it
    _, handles = build_diagram(scenario)
    names = {s.get_name() for s in handles.servo.GetSystems()}
    assert "friction_model" in names, names
    off = load_scenario(PRESS, overrides=["servo.friction_feedforward=false"])
    _, plain = build_diagram(off)
    assert "friction_model" not in {s.get_name() for s in plain.servo.GetSystems()}
    assert "friction_feedforward" not in as_dict(off)["servo"]
    assert as_dict(scenario)["servo"]["friction_feedforward"] is True
    paper = load_scenario(DIAGRAMS / "paper_frontal_push.yaml")
    assert "friction_feedforward" not in as_dict(paper)["servo"], "the paper's study key unchanged"


def first_contact(overrides):
    """A short run of the press with the model error alone, to past the first impact's bounce."""
    scenario = load_scenario(PRESS, overrides=["duration_s=0.4", "hardware.only=[model_error]", *overrides])
    run = simulate(scenario)
    assert run.stats["stopped_early"] is None, run.stats["stopped_early"]
    return run.extra_logs["task"]


def test_a_bounce_at_first_contact_is_no_breakthrough():
    """The model error alone: the first impact (16 N at 10 mm/s) bounces the tip off the plate for
    a few ms while the desired force still ramps. Without persistence and arming (
    `loss_persistence_s: 0`, `loss_armed_fraction: 0`) that is taken for a breakthrough and the task
    stops feeding; with the defaults (20 ms, 0.9 of the first phase's force) it presses on to 20 N."""
    task = first_contact(["task.loss_persistence_s=0", "task.loss_armed_fraction=0"])
    assert task[-1, 2] > 0, "the bounce taken for a loss of force"
    task = first_contact([])
    t_c, lost = task[-1, 0], task[-1, 2]
    assert t_c > 0 and lost == -1.0, (t_c, lost)


@pytest.mark.parametrize(
    "override, field",
    [
        ("task.loss_persistence_s=-0.01", "task.loss_persistence_s"),
        ("task.loss_persistence_s=nan", "task.loss_persistence_s"),
        ("task.loss_armed_fraction=1.5", "task.loss_armed_fraction"),
        ("task.loss_armed_fraction=-1", "task.loss_armed_fraction"),
    ],
)
def test_bad_loss_rule_fields_are_one_error_line(override, field):
    with pytest.raises(ScenarioError) as error:
        load_scenario(PRESS, overrides=[override])
    message = str(error.value)
    assert field in message and "\n" not in message, message


def tangential_before_contact_m(gain_per_s: float) -> tuple[float, float]:
    """The largest and the last tangential offset of the tool point from the commanded path point over
    the approach (0.2 s, before the contact at ~0.21 s), the model error alone."""
    scenario = load_scenario(PRESS, overrides=["duration_s=0.2", "hardware.only=[model_error]",
                                               f"task.tangential_integral_gain_per_s={gain_per_s}"])  # fmt: skip
    diagram, handles = build_diagram(scenario)
    run = run_built(scenario, diagram, handles)
    assert run.stats["stopped_early"] is None, run.stats["stopped_early"]
    a_W = handles.source.feed.axis_W
    error = run.tool_position_m["measured"] - handles.source.path_point_W(0.0, -1.0)
    tangential = np.linalg.norm(error - np.outer(error @ a_W, a_W), axis=1)
    return float(tangential.max()), float(tangential[-1])


def test_tangential_integral_takes_out_the_model_errors_offset():
    """The model error's gravity sags the tool point across its axis before the tip touches (measured:
    0.20 mm at 0.2 s, what is left of the realistic press's tangential figure); the integral on the
    measured tool point's tangential error (`task.tangential_integral_gain_per_s: 20`) brings it back
    (measured: 0.017 mm at 0.2 s). Off (0, the default) the trajectory is the paper's."""
    _, off = tangential_before_contact_m(0.0)
    worst, on = tangential_before_contact_m(20.0)
    assert off > 0.15e-3, f"the offset this corrects: {1e3 * off:.3f} mm"
    assert on < 0.05e-3 and on < off / 4, (off, on)
    assert worst < 0.2e-3, worst
    assert load_scenario(DIAGRAMS / "contact_press.yaml").task.tangential_integral_gain_per_s == 0.0


@pytest.mark.parametrize("value", ["-1", "nan", "60"])
def test_bad_tangential_integral_gain_is_one_error_line(value):
    with pytest.raises(ScenarioError) as error:
        load_scenario(PRESS, overrides=[f"task.tangential_integral_gain_per_s={value}"])
    message = str(error.value)
    assert "task.tangential_integral_gain_per_s" in message and "\n" not in message, message


def test_the_tangential_integral_and_the_relief_exclude_each_other():
    with pytest.raises(ScenarioError) as error:
        load_scenario(PRESS, overrides=["task.tangential_integral_gain_per_s=20",
                                        "task.tangential_relief_m_per_s_per_N=1e-5"])  # fmt: skip
    message = str(error.value)
    assert "task.tangential_integral_gain_per_s" in message and "relief" in message and "\n" not in message


def layers_max_error_pct(guard_N: float) -> float:
    """The realistic layers' largest |F − F_d|/F_d (%, the contact's normal force) from the end of the
    first hold to 2.1 s (past the crossing into the stiff layer at ~2.0 s), with that force guard."""
    scenario = load_scenario(LAYERS, overrides=["duration_s=2.1", f"task.force_guard_N={guard_N}"])
    diagram, handles = build_diagram(scenario)
    run = run_built(scenario, diagram, handles)
    assert run.stats["stopped_early"] is None, run.stats["stopped_early"]
    a_W = -np.asarray(scenario.contact.bodies[0].X_WB.rotation().matrix()[:, 2])
    F_n = -run.extra_logs["contact_force_W"] @ a_W
    t_c, F_d = run.extra_logs["task"][-1, 0], run.extra_logs["task"][:, 1]
    phase = scenario.task.phases[0]
    window = run.t_s >= t_c + phase.ramp_s + phase.hold_s
    assert F_n[window].min() > scenario.task.contact_threshold_N, "no loss of contact"
    return float(100 * (np.abs(F_n[window] - F_d[window]) / F_d[window]).max())


def test_force_guard_keeps_the_realistic_layers_within_five_percent():
    """At the crossing the stiff layer's force builds within the anchor period, faster than the loop's
    next anchor reads it; the guard stops the feed between anchors once the sensed force exceeds the
    desired by 0.5 N (measured, seed 0: 3.58 % guarded; 6.59 % without the guard, at the crossing)."""
    guarded = layers_max_error_pct(0.5)
    unguarded = layers_max_error_pct(0.0)
    assert guarded <= 5.0 < unguarded, (guarded, unguarded)


def test_the_force_guard_is_not_for_the_force_aware_law():
    scenario = load_scenario(DIAGRAMS / "contact_press_force_aware.yaml", overrides=["task.force_law=adaptive",
                                                                                     "task.force_guard_N=0.5"])  # fmt: skip
    with pytest.raises(ScenarioError) as error:
        build_diagram(scenario)
    message = str(error.value)
    assert "task.force_guard_N" in message and "force_aware" in message and "\n" not in message, message
