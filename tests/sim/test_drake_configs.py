"""The scenario's `plant` and `simulator` sections are Drake's configuration types field for field."""

import dataclasses

import pytest
from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed
from pydrake.multibody.plant import MultibodyPlantConfig
from pydrake.systems.analysis import SimulatorConfig

from kernel_drake.sim.drake_configs import PlantSection, SimulatorSection, adopt
from kernel_drake.sim.scenario import loads_scenario

PAIRS = [(PlantSection, MultibodyPlantConfig), (SimulatorSection, SimulatorConfig)]


@pytest.mark.parametrize(("ours", "drakes"), PAIRS)
def test_the_same_fields_and_defaults_as_drakes(ours, drakes):
    assert yaml_dump_typed(ours()) == yaml_dump_typed(drakes())  # names, order and default values


@pytest.mark.parametrize(("ours", "drakes"), PAIRS)
def test_drake_gives_drakes_type_of_the_same_values_and_adopt_takes_it_back(ours, drakes):
    text = yaml_dump_typed(ours())
    changed = {f.name: _other(getattr(ours(), f.name)) for f in dataclasses.fields(ours)}
    mine = ours(**changed)
    theirs = mine.drake()
    assert isinstance(theirs, drakes)
    assert yaml_dump_typed(theirs) == yaml_dump_typed(mine) != text
    assert adopt(ours, theirs) == mine and adopt(ours, mine) is mine
    assert yaml_dump_typed(yaml_load_typed(schema=drakes, data=yaml_dump_typed(mine))) == yaml_dump_typed(mine)


def _other(value):
    """A value of the same type as `value`, not equal to it, that Drake's loader accepts."""
    if isinstance(value, bool):
        return not value
    if isinstance(value, float):
        return value * 2 + 0.5
    return {"hydroelastic_with_fallback": "point", "lagged": "sap", "polygon": "triangle",
            "runge_kutta3": "runge_kutta2"}[value]  # fmt: skip


def test_a_drake_config_set_from_python_is_taken_as_the_section():
    scenario = loads_scenario("duration_s: 0.5\n")
    scenario.simulator = SimulatorConfig(integration_scheme="runge_kutta5", max_step_size=0.001, accuracy=1e-10)
    scenario.validate()
    assert isinstance(scenario.simulator, SimulatorSection)
    assert (scenario.simulator.integration_scheme, scenario.simulator.accuracy) == ("runge_kutta5", 1e-10)
