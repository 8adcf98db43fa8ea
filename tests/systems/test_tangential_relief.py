"""The tangential relief of the force task (`task.tangential_relief_m_per_s_per_N`): with the kernel
self-motion running at a tip that friction holds, the arm's deflection changes with the posture and
the tangential contact force builds up; yielding the commanded tool point to it keeps it near zero
(a short press of diagrams/contact_press_arm8.yaml, 20 N), with the press's figures unchanged."""

import numpy as np
import pytest

from kernel_drake.experiments.contact import contact_metrics, contact_profile, surface_normal_W
from kernel_drake.sim.builder import build_diagram, run_built
from kernel_drake.sim.scenario import ScenarioError, load_scenario
from tests.helpers import DIAGRAMS

PRESS = DIAGRAMS / "contact_press_arm8.yaml"


def tangential_contact_N(overrides):
    scenario = load_scenario(PRESS, overrides=["duration_s=1.0", *overrides])
    diagram, handles = build_diagram(scenario)
    run = run_built(scenario, diagram, handles)
    a_W, f_W = surface_normal_W(scenario), run.extra_logs["contact_force_W"]
    tangential = np.linalg.norm(f_W - np.outer(f_W @ a_W, a_W), axis=1)
    return tangential, contact_metrics(scenario, contact_profile(run, scenario, handles.source, handles.arm))


def test_the_relief_keeps_the_friction_load_of_the_self_motion_near_zero():
    held, held_row = tangential_contact_N([])
    relieved, row = tangential_contact_N(["task.tangential_relief_m_per_s_per_N=1e-4"])
    assert held[-1] > 5.0, "friction holds the tip: the self-motion builds a tangential load"
    assert relieved[-1] < 1.0 and relieved[-1] < 0.2 * held[-1]
    assert row["ss_error_pct"] <= 1.0 and row["tangential_mm"] <= 0.2 and row["orientation_mrad"] <= 2.0, row
    assert abs(row["tangential_mm"] - held_row["tangential_mm"]) < 0.01, "the tip itself stays where it is"


def test_a_negative_relief_gain_is_an_error_naming_the_field():
    with pytest.raises(ScenarioError, match=r"task\.tangential_relief_m_per_s_per_N"):
        load_scenario(PRESS, overrides=["task.tangential_relief_m_per_s_per_N=-1e-4"])
