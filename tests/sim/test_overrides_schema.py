"""Field paths of `--set` checked against the Scenario schema before they are applied."""

import pytest

from kernel_drake.config import ScenarioError
from kernel_drake.sim.overrides import PathProblem, parse_path, schema_problem
from kernel_drake.sim.scenario import Scenario, loads_scenario


@pytest.mark.parametrize("path", ["pushes[0].peak_N", "arm.q0_rad[6]", "kernel.anchor", "simulator.integration_scheme"])
def test_a_field_of_the_schema_is_no_problem(path):
    assert schema_problem(parse_path(path), Scenario) is None


def test_a_misspelt_field_says_where_and_what_is_there():
    problem = schema_problem(parse_path("pushes[0].peak_n"), Scenario)
    assert problem.done == "pushes[0]" and problem.step == "peak_n" and "peak_N" in problem.fields
    assert schema_problem(parse_path("duration_s[0]"), Scenario) == PathProblem("duration_s", 0, None)


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("pushes[0].peak_n=20", "--set pushes[0].peak_n=20: unknown field (did you mean 'peak_N'?)"),
        ("kernl.anchor=planned", "--set kernl.anchor=planned: unknown field (did you mean 'kernel'?)"),
        ("pushes[0].peak_N=abc", "--set pushes[0].peak_N=abc: pushes[0].peak_N: expected a float, got 'abc'"),
        ("pushes[0]={peak_N: -1}", "--set pushes[0]={peak_N: -1}: pushes[0].peak_N: must not be negative, got -1.0"),
        ("kernel.period_s=0.5", None),  # valid: the file's own mistake below names the file
    ],
)
def test_the_error_names_the_argument_that_set_the_field(override, message):
    text = "duration_s: 0.5\n" if message else "duration_s: -0.5\n"
    with pytest.raises(ScenarioError) as caught:
        loads_scenario(text, source="<scenario>", overrides=[override])
    assert str(caught.value) == (message or "<scenario>: duration_s: must be positive, got -0.5")
