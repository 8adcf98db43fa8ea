"""The Python API, hostile: scenario fields set from Python to any value, and the bounds that keep
the arithmetic finite (quantisation steps), each checked as the file loader checks them.

Generated cases: any field of any section (list entries and pushes included) set from Python to
any YAML-able value; `validate` either raises one `ScenarioError` line naming that field, or
accepts it, and then the same value written in a file loads too (Python is never laxer than a
file). Then the regressions: `s.pushes = "abc"; build_diagram(s)`, `s.random_seed = 1.5;
simulate(s)`, the error lines that named the wrong field, subnormal quantisation steps.
"""

import copy
import dataclasses
import typing

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from kernel_drake.sim.builder import build_diagram, simulate
from kernel_drake.sim.scenario import Scenario, ScenarioError, load_scenario, loads_scenario
from kernel_drake.systems.hardware.config import MIN_RESOLUTION

from helpers import DIAGRAMS

SEEDED = settings(deadline=None, derandomize=True, database=None, suppress_health_check=list(HealthCheck))
BASE_TEXT = (DIAGRAMS / "paper_frontal_push.yaml").read_text()
BASE = loads_scenario(BASE_TEXT, overrides=["duration_s=0.05", "log_period_s=0.01"])


def _paths(kind, prefix=()) -> list[tuple]:
    """Every settable field path of a config dataclass (not Drake's own config types)."""
    out = []
    for f in dataclasses.fields(kind):
        hint = typing.get_type_hints(kind)[f.name]
        path = (*prefix, f.name)
        out.append(path)
        if dataclasses.is_dataclass(hint):
            out += _paths(hint, path)
    return out


PATHS = [p for p in _paths(Scenario) if p[0] != "simulator"] + [("pushes", 0, "peak_N"), ("pushes", 0, "vector")]
yaml_values = st.recursive(
    st.none() | st.booleans() | st.integers(-(10**6), 10**6) | st.floats(-1e6, 1e6) | st.text(max_size=10),
    lambda inner: (
        st.lists(inner, max_size=7) | st.dictionaries(st.sampled_from(["a", "peak_N", "x"]), inner, max_size=2)
    ),
    max_leaves=8,
)


def _set(obj, path, value):
    for step in path[:-1]:
        obj = obj[step] if isinstance(step, int) else getattr(obj, step)
    if isinstance(path[-1], int):
        obj[path[-1]] = value
    else:
        setattr(obj, path[-1], value)


def _name(path) -> str:
    return "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in path).lstrip(".")


@settings(SEEDED, max_examples=1000)
@given(path=st.sampled_from(PATHS), value=yaml_values)
def test_any_field_set_from_python_is_checked_as_a_file_would_be(path, value):
    scenario = copy.deepcopy(BASE)
    _set(scenario, path, value)
    try:
        scenario.validate()
    except ScenarioError as error:
        message = str(error)
        assert "\n" not in message, message
        if path[-1] not in ("q0_rad", "direction", "vector", "anchor"):  # cross-section checks name another
            assert f"{_name(path)}" in message or _name(path[:1]) in message, (path, message)
        return
    tree = yaml.safe_load(BASE_TEXT)
    node = tree
    for step in path[:-1]:
        node = node.setdefault(step, {}) if isinstance(step, str) else node[step]
    node[path[-1]] = value
    loads_scenario(yaml.safe_dump(tree), overrides=["duration_s=0.05", "log_period_s=0.01"])  # accepted too


@pytest.mark.parametrize(
    ("change", "call", "says"),
    [
        (lambda s: setattr(s, "pushes", "abc"), build_diagram, "pushes: expected a list, got 'abc'"),
        (lambda s: setattr(s, "random_seed", 1.5), simulate, "random_seed: expected int, got 1.5"),
        (lambda s: setattr(s.arm, "q0_rad", [0.0, "x"]), simulate, "arm.q0_rad[1]: expected float, got 'x'"),
        (lambda s: setattr(s.pushes[0], "peak_N", True), build_diagram, "pushes[0].peak_N: expected float, got True"),
        (lambda s: setattr(s, "hardware", None), build_diagram, "hardware: expected HardwareConfig, got None"),
    ],
)
def test_a_wrong_type_set_from_python_is_one_scenario_error_line(change, call, says):
    scenario = copy.deepcopy(BASE)
    change(scenario)
    with pytest.raises(ScenarioError) as caught:
        call(scenario)
    assert says in str(caught.value) and "\n" not in str(caught.value), str(caught.value)


@pytest.mark.parametrize(
    ("text", "says"),
    [
        ("hardware: {actuators: {delay_samples: 1.5}}", "hardware.actuators.delay_samples: expected int, got 1.5"),
        ("arm: {sensor_between: [1, 2]}", "arm.sensor_between[0]: expected str, got 1"),
        ("pushes: [{peak_N: x}]", "pushes[0].peak_N: expected a float, got 'x'"),
    ],
)
def test_an_error_in_a_nested_field_names_that_field(text, says):
    with pytest.raises(ScenarioError, match=None) as caught:
        loads_scenario(f"name: n\nduration_s: 0.05\n{text}\n")
    assert says in str(caught.value), str(caught.value)


@pytest.mark.parametrize(
    ("override", "field"),
    [
        ("hardware.sensor.resolution=[1.0e-310, 0, 0, 0, 0, 0]", "hardware.sensor.resolution"),
        (
            "hardware.actuators.torque_resolution_Nm=[1.0e-310, 0, 0, 0, 0, 0, 0]",
            "hardware.actuators.torque_resolution_Nm",
        ),
        (
            "hardware.actuators.torque_resolution_Nm=[5.0e-10, 0, 0, 0, 0, 0, 0]",
            "hardware.actuators.torque_resolution_Nm",
        ),
        (
            "hardware.encoders.counts_per_revolution=[1.0e11, 4, 4, 4, 4, 4, 4]",
            "hardware.encoders.counts_per_revolution",
        ),
    ],
)
def test_a_quantisation_step_below_the_minimum_is_refused(override, field):
    with pytest.raises(ScenarioError, match=field.replace(".", r"\.")) as caught:
        loads_scenario(BASE_TEXT, overrides=[override])
    assert f"{MIN_RESOLUTION:g}" in str(caught.value)


def test_the_smallest_quantisation_steps_give_a_finite_run_close_to_the_ideal_one():
    """At the minimum step the quantisers round nothing that matters: the run is the ideal one to 1e-6 rad."""
    ideal = simulate(load_scenario(DIAGRAMS / "paper_frontal_push.yaml", overrides=["duration_s=0.3"]))
    steps = ["hardware.sensor.resolution=[1.0e-9, 1.0e-9, 1.0e-9, 1.0e-9, 1.0e-9, 1.0e-9]",
             "hardware.actuators.torque_resolution_Nm=[1.0e-9, 1.0e-9, 1.0e-9, 1.0e-9, 1.0e-9, 1.0e-9, 1.0e-9]"]  # fmt: skip
    fine = simulate(load_scenario(DIAGRAMS / "paper_frontal_push.yaml", overrides=["duration_s=0.3", *steps]))
    assert not fine.stats["stopped_early"]
    gap = abs(fine.orientation_error_rad["measured"] - ideal.orientation_error_rad["measured"]).max()
    assert gap < 1e-6, gap
