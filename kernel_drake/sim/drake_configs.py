"""The scenario's `plant` and `simulator` sections: Drake's `MultibodyPlantConfig` and
`SimulatorConfig`, field for field and default for default, as plain dataclasses, so that loading,
checking and printing a scenario needs neither Drake's plant nor its simulator (they load with the
first diagram). `drake()` gives Drake's own type where the plant and the simulator are built;
`adopt` takes Drake's type (set from Python) as the section. tests/sim/test_drake_configs.py holds
the fields and defaults to Drake's."""

from dataclasses import dataclass, fields

from kernel_drake.imports import lazy

drake_plant = lazy("pydrake.multibody.plant")
drake_analysis = lazy("pydrake.systems.analysis")


@dataclass
class PlantSection:
    """Drake's `MultibodyPlantConfig` (its fields and defaults; see Drake's documentation)."""

    time_step: float = 0.001
    use_sampled_output_ports: bool = True
    penetration_allowance: float = 0.001
    stiction_tolerance: float = 0.0001
    contact_model: str = "hydroelastic_with_fallback"
    discrete_contact_approximation: str = "lagged"
    sap_near_rigid_threshold: float = 1.0
    contact_surface_representation: str = "polygon"
    adjacent_bodies_collision_filters: bool = True

    def drake(self):
        """Drake's `MultibodyPlantConfig` of these fields."""
        return drake_plant.MultibodyPlantConfig(**_values(self))


@dataclass
class SimulatorSection:
    """Drake's `SimulatorConfig` (its fields and defaults; see Drake's documentation)."""

    integration_scheme: str = "runge_kutta3"
    max_step_size: float = 0.1
    accuracy: float = 0.0001
    use_error_control: bool = True
    start_time: float = 0.0
    target_realtime_rate: float = 0.0
    publish_every_time_step: bool = False

    def drake(self):
        """Drake's `SimulatorConfig` of these fields."""
        return drake_analysis.SimulatorConfig(**_values(self))


def _values(section) -> dict:
    return {f.name: getattr(section, f.name) for f in fields(section)}


def adopt(kind: type, value):
    """`value` as a `kind` section: itself if it is one, a copy of its fields if it is Drake's
    type of the same fields (set from Python), else unchanged (the type check names it)."""
    if isinstance(value, kind) or not all(hasattr(value, f.name) for f in fields(kind)):
        return value
    return kind(**{f.name: getattr(value, f.name) for f in fields(kind)})
