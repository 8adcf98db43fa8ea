"""A scenario: what to simulate, as dataclasses loaded with pydrake's `yaml_load_typed`.

A scenario file says *what* (start configuration, kernel law, re-anchoring, gains, sensor,
pushes, duration); `kernel_drake.sim.builder` says *how* it is wired. Unknown keys are errors.
Each config dataclass validates its own fields (`validate`); `Scenario.validate` adds what ties
sections together. `load_scenario(path)` returns a validated `Scenario` or raises
`ScenarioError`, whose message is one line: ``<file>: <field>: <reason>``.
"""

import contextlib
import copy
import dataclasses
import functools
from dataclasses import dataclass, field
from pathlib import Path

from kernel_drake.config import (
    ConfigError,
    ScenarioError,
    attached,
    check_types,
    load_typed,
    parse_yaml,
    plain,
    read_text,
    scenario_choice,
    scenario_error,
    scenario_number,
)
from kernel_drake.kinematics.law_config import CALIBRATED_Q7_RATE_RAD_PER_S, KERNEL_LAWS
from kernel_drake.robot.arm_config import ArmConfig
from kernel_drake.sim.drake_configs import PlantSection, SimulatorSection, adopt
from kernel_drake.sim.overrides import apply as apply_overrides
from kernel_drake.sim.overrides import set_argument
from kernel_drake.systems.contact_config import ContactBody, ContactConfig
from kernel_drake.systems.drilling_config import DrillingConfig, validate_drilling
from kernel_drake.systems.hardware.config import HardwareConfig
from kernel_drake.systems.kernel_config import ANCHOR_SOURCES, KernelConfig
from kernel_drake.systems.push_config import PushConfig
from kernel_drake.systems.sensor_config import SensorConfig
from kernel_drake.systems.servo_config import ServoConfig
from kernel_drake.systems.stop_config import StopConfig
from kernel_drake.systems.task_config import TaskConfig

__all__ = [
    "ANCHOR_SOURCES",
    "CALIBRATED_Q7_RATE_RAD_PER_S",
    "KERNEL_LAWS",
    "ArmConfig",
    "KernelConfig",
    "PushConfig",
    "Scenario",
    "ScenarioError",
    "SensorConfig",
    "ServoConfig",
    "as_dict",
    "load_scenario",
    "loads_scenario",
]

INTEGRATORS = (
    "runge_kutta2",
    "runge_kutta3",
    "runge_kutta5",
    "radau3",
    "implicit_euler",
    "semi_explicit_euler",
    "explicit_euler",
    "bogacki_shampine3",
    "velocity_implicit_euler",
    "radau1",
)  # not CENIC: Drake #24061
# Bounds that keep every accepted scenario finite in time and memory.
MAX_SAMPLES = 200_000  # servo, sensor, anchor and log samples per run (200 s at the default 1 kHz)
MAX_STEPS = 400_000  # fixed integrator steps per run
MAX_PUSHES = 100
MIN_PERIOD_S = 1e-5


CONTACT_MODELS = ("point", "hydroelastic", "hydroelastic_with_fallback")
DISCRETE_APPROXIMATIONS = ("", "tamsi", "sap", "similar", "lagged")
PLANT_FIELDS = ("time_step", "contact_model", "discrete_contact_approximation", "penetration_allowance",
                "stiction_tolerance", "sap_near_rigid_threshold", "contact_surface_representation",
                "use_sampled_output_ports", "adjacent_bodies_collision_filters")  # fmt: skip


def _default_plant() -> PlantSection:
    # The continuous plant (time step 0) of the paper's scenarios; a contact scenario chooses
    # Drake's discrete SAP plant (docs/contact.md).
    return PlantSection(time_step=0.0)


def plant_fields(plant: PlantSection) -> dict:
    """The fields of Drake's plant configuration, as a plain dict."""
    return {name: getattr(plant, name) for name in PLANT_FIELDS}


def _validate_plant(plant: PlantSection, duration_s: float) -> None:
    """Drake's MultibodyPlantConfig, as far as a run here can use it."""
    scenario_number("plant.time_step", plant.time_step, non_negative=True)
    if plant.time_step and not MIN_PERIOD_S <= plant.time_step <= 0.01:
        raise scenario_error(
            "plant.time_step", f"0 (continuous) or {MIN_PERIOD_S:g} to 0.01 s, got {plant.time_step:g}"
        )
    if plant.time_step and duration_s / plant.time_step > MAX_STEPS:
        raise scenario_error("plant.time_step", f"duration_s / time_step = {duration_s / plant.time_step:.3g} "
                             f"steps, more than {MAX_STEPS:,}")  # fmt: skip
    scenario_choice("plant.contact_model", plant.contact_model, CONTACT_MODELS)
    scenario_choice("plant.discrete_contact_approximation", plant.discrete_contact_approximation,
                    DISCRETE_APPROXIMATIONS)  # fmt: skip
    scenario_choice("plant.contact_surface_representation", plant.contact_surface_representation,
                    ("polygon", "triangle"))  # fmt: skip
    for name in ("penetration_allowance", "stiction_tolerance", "sap_near_rigid_threshold"):
        scenario_number(f"plant.{name}", getattr(plant, name), positive=True)


def _default_simulator() -> SimulatorSection:
    # Fixed-step RK2 at the servo period: between samples the plant sees held torques and is not
    # stiff; tests/test_accuracy.py bounds its error against RK5 at accuracy 1e-10.
    return SimulatorSection(integration_scheme="runge_kutta2", max_step_size=0.001, use_error_control=False)


def _validate_simulator(sim: SimulatorSection, duration_s: float) -> None:
    """Drake's SimulatorConfig, as far as a run here can use it."""
    scenario_number("simulator.max_step_size", sim.max_step_size, positive=True)
    if sim.max_step_size < 1e-6:
        raise scenario_error("simulator.max_step_size", f"{sim.max_step_size:g} s is below 1e-6 s")
    if duration_s / sim.max_step_size > MAX_STEPS:  # every step is at most max_step_size long
        raise scenario_error("simulator.max_step_size", f"duration_s / max_step_size = "
                             f"{duration_s / sim.max_step_size:.3g} steps, more than {MAX_STEPS:,}")  # fmt: skip
    scenario_number("simulator.accuracy", sim.accuracy, positive=True)
    if not 1e-12 <= sim.accuracy <= 1.0:
        raise scenario_error("simulator.accuracy", f"must be in [1e-12, 1], got {sim.accuracy:g}")
    scenario_number("simulator.start_time", sim.start_time)
    if sim.start_time != 0.0:
        raise scenario_error("simulator.start_time", "runs start at 0 s")
    scenario_number("simulator.target_realtime_rate", sim.target_realtime_rate, non_negative=True)
    if sim.target_realtime_rate and not 0.1 <= sim.target_realtime_rate <= 1000:
        raise scenario_error("simulator.target_realtime_rate", "0 (as fast as possible) or 0.1 to 1000")
    if sim.integration_scheme not in INTEGRATORS:
        raise scenario_error(
            "simulator.integration_scheme",
            f"{sim.integration_scheme!r} is not supported here; one of {', '.join(INTEGRATORS)}",
        )


@dataclass
class Scenario:
    """One simulation run. `source` (not a field) names where it came from in errors: the file
    `load_scenario` read, or ``<scenario>``."""

    source = "<scenario>"

    name: str = ""
    description: str = ""
    duration_s: float = 3.0
    arm: ArmConfig = field(default_factory=ArmConfig)
    kernel: KernelConfig = field(default_factory=KernelConfig)
    servo: ServoConfig = field(default_factory=ServoConfig)
    sensor: SensorConfig = field(default_factory=SensorConfig)
    pushes: list[PushConfig] = field(default_factory=list)
    drilling: DrillingConfig = field(
        default_factory=DrillingConfig
    )  # off without layers (kernel_drake.systems.drilling)
    stop: StopConfig = field(default_factory=StopConfig)
    hardware: HardwareConfig = field(
        default_factory=HardwareConfig
    )  # kernel_drake.systems.hardware.config; default: ideal
    simulator: SimulatorSection = field(default_factory=_default_simulator)  # Drake's SimulatorConfig
    plant: PlantSection = field(default_factory=_default_plant)  # Drake's MultibodyPlantConfig; default: continuous
    contact: ContactConfig = field(default_factory=ContactConfig)  # off without bodies
    task: TaskConfig = field(default_factory=TaskConfig)  # off without an approach speed
    log_period_s: float = 0.005
    random_seed: int = 0

    def validate(self) -> None:
        """Every field that does not need the arm model (that is checked when building); an error
        names the scenario's `source`."""
        self.simulator = adopt(SimulatorSection, self.simulator)  # Drake's SimulatorConfig set from Python
        self.plant = adopt(PlantSection, self.plant)
        with attached(self.source):
            check_types(self, error=ScenarioError)  # fields set from Python: the types the loader makes
            self._validate_fields()

    def _validate_fields(self) -> None:
        scenario_number("duration_s", self.duration_s, positive=True)
        if not 0 <= self.random_seed < 2**32:
            raise scenario_error("random_seed", f"must be in [0, 2^32), got {self.random_seed}")
        scenario_number("log_period_s", self.log_period_s, positive=True)
        if self.log_period_s > self.duration_s:
            raise scenario_error("log_period_s", "longer than duration_s")
        for section in (self.arm, self.kernel, self.servo, self.sensor, self.stop, self.hardware, self.contact,
                        self.task):  # fmt: skip
            _validate_once(section, section.validate)
        if len(self.pushes) > MAX_PUSHES:
            raise scenario_error("pushes", f"{len(self.pushes)} pushes, more than {MAX_PUSHES}")
        for i, push in enumerate(self.pushes):
            _validate_once(push, functools.partial(push.validate, f"pushes[{i}]"))
        self._validate_samples()
        validate_drilling(self)
        self._validate_across_sections()
        _validate_simulator(self.simulator, self.duration_s)
        _validate_plant(self.plant, self.duration_s)
        self._validate_task()
        rate = self.simulator.target_realtime_rate
        if rate and self.duration_s / rate > self.stop.max_wall_time_s:
            raise scenario_error("simulator.target_realtime_rate", f"duration_s / target_realtime_rate = "
                                 f"{self.duration_s / rate:.3g} s of wall time, beyond stop.max_wall_time_s")  # fmt: skip

    def _validate_task(self) -> None:
        """What a force task needs of the other sections."""
        k = self.kernel
        if not self.task.enabled:
            return
        if not self.contact.enabled:
            raise scenario_error("task", "a force task needs a contact world (contact.bodies)")
        if self.drilling.enabled:
            raise scenario_error("task", "not with a drilling section (both drive the feed)")
        if k.method != "kernel" or k.law not in ("linear", "force_aware"):
            raise scenario_error("kernel.method", "a force task runs the kernel source (method kernel, "
                                 "law linear or force_aware)")  # fmt: skip
        if self.task.method != "kernel" and k.law != "linear":
            raise scenario_error("task.method", f"{self.task.method} holds the posture: no kernel law but linear "
                                 "(its self-motion does not run)")  # fmt: skip
        if self.task.known_push and not self.pushes:
            raise scenario_error("task.known_push", "no pushes to know (the scenario has no pushes section)")
        if self.task.method != "kernel" and self.servo.period_s == 0:
            raise scenario_error("task.method", f"{self.task.method} is a sampled controller: servo.period_s > 0")
        if k.period_s == 0:
            raise scenario_error("kernel.period_s", "the force loop runs at the anchors: must be positive")

    def _validate_samples(self) -> None:
        for name, period in (
            ("log_period_s", self.log_period_s),
            ("servo.period_s", self.servo.period_s),
            ("sensor.period_s", self.sensor.period_s),
            ("kernel.period_s", self.kernel.period_s),
        ):
            if period > 0 and period < MIN_PERIOD_S:
                raise scenario_error(name, f"{period:g} s is below {MIN_PERIOD_S:g} s")
            if period > 0 and self.duration_s / period > MAX_SAMPLES:
                raise scenario_error(
                    name,
                    f"duration_s / {name} = {self.duration_s / period:.3g} samples "
                    f"exceeds {MAX_SAMPLES:,} (a shorter run or a longer period)",
                )

    def _validate_across_sections(self) -> None:
        k, v = self.kernel, self.servo
        if k.method == "pseudoinverse":
            if k.period_s != 0:
                raise scenario_error(
                    "kernel.period_s",
                    "not used by method pseudoinverse (it steps every servo sample); leave it 0",
                )
            if v.period_s == 0:
                raise scenario_error(
                    "kernel.method", "pseudoinverse steps at the servo period: servo.period_s must be positive"
                )
            if k.task_gain_per_s * v.period_s >= 1.0:
                raise scenario_error(
                    "kernel.task_gain_per_s", "K_task × servo period must be below 1 for a stable step"
                )
        if k.anchor != "planned" and k.period_s > 0 and v.period_s > 0:
            ratio = k.period_s / v.period_s
            if abs(ratio - round(ratio)) > 1e-6 or round(ratio) < 1:
                raise scenario_error(
                    "kernel.period_s",
                    f"online anchors need a whole number of servo samples (period_s / servo.period_s = {ratio:.6g})",
                )


SECTIONS = {
    "stop": StopConfig,
    "arm": ArmConfig,
    "kernel": KernelConfig,
    "servo": ServoConfig,
    "sensor": SensorConfig,
    "hardware": HardwareConfig,
    "simulator": SimulatorSection,
    "drilling": DrillingConfig,
    "plant": PlantSection,
    "task": TaskConfig,
}


def _typed(tree, share: bool = False) -> Scenario:
    """The Scenario of a YAML tree: each section loaded by `yaml_load_typed` on its own, so an
    error names its field; with `share`, sections typed before are shared, not copied."""
    if tree is None:
        return Scenario()
    if not isinstance(tree, dict):
        raise scenario_error("<root>", f"expected a mapping of scenario fields, got {type(tree).__name__}")
    nested = set(SECTIONS) | {"pushes", "contact"}
    top = {key: value for key, value in tree.items() if key not in nested}
    scenario = _section(Scenario, top, "", share)
    scenario = copy.copy(scenario) if share else scenario  # its sections are set here
    for key, schema in SECTIONS.items():
        if key in tree:  # over the scenario's defaults (ours for the simulator, not Drake's)
            setattr(scenario, key, _section(schema, tree[key], key, share))
    if "contact" in tree:
        scenario.contact = _contact(tree["contact"])
    if "pushes" in tree:
        pushes = tree["pushes"]
        if not isinstance(pushes, list):
            raise scenario_error("pushes", f"expected a list of pushes, got {type(pushes).__name__}")
        scenario.pushes = [_section(PushConfig, push, f"pushes[{i}]", share) for i, push in enumerate(pushes)]
    return scenario


SECTION_CACHE = 4096  # sections typed once per distinct YAML node (a study's points share most of theirs)


def _section(schema, node, where: str, share: bool):
    """`load_typed(schema, node)` over the scenario's default for the field `where` (a section's
    name, a push's index or "" for the top level): typed once per distinct node (its `repr`: the
    types of its values too) and copied (unless `share`), so a study's thousands of points of one
    base type each section once."""
    try:
        text = repr(node)
    except RecursionError:  # a node nested beyond repr's depth: the loader says what is wrong with it
        text = None
    if text is None or len(text) > 100_000:
        return _load_section(schema, node, where)
    typed = _section_once(schema, where, text, _Node(node))
    return typed if share else copy.deepcopy(typed)


class _Node:
    """A YAML node carried into the cache without taking part in its key (its `repr` is the key)."""

    def __init__(self, node):
        self.node = node

    def __eq__(self, other):
        return isinstance(other, _Node)

    def __hash__(self):
        return 0


@functools.lru_cache(maxsize=SECTION_CACHE)
def _section_once(schema, where: str, text: str, node: _Node):
    typed = _load_section(schema, node.node, where)
    if dataclasses.is_dataclass(typed):  # every section (the plant and simulator too: `sim.drake_configs`)
        check_types(typed, where=where, error=ScenarioError)  # as `Scenario.validate` does: once per node
    if len(_SHARED) > 4 * SECTION_CACHE:
        _SHARED.clear()  # then they are validated and made plain again, once more each
    for obj in [typed, *(vars(typed).values() if schema is Scenario else ())]:
        if dataclasses.is_dataclass(obj):  # a section a shared scenario holds as it is
            _SHARED[id(obj)] = [obj, None, False]
    return typed


# The sections of the shared scenarios (`resolve_shared`), never changed: id -> [the section, its
# `plain` dict once made, whether it validated]. Holding the section keeps its id from being reused.
_SHARED: dict[int, list] = {}


def _shared(obj) -> list | None:
    entry = _SHARED.get(id(obj))
    return entry if entry is not None and entry[0] is obj else None


def _validate_once(section, validate) -> None:
    """`validate()` of a section, once for a shared one (`resolve_shared`: it does not change)."""
    entry = _shared(section)
    if entry is not None and entry[2]:
        return
    validate()
    if entry is not None:
        entry[2] = True


def _plain_shared(value):
    """`plain(value)`, a shared section's made once (a copy of its top level: `as_dict` edits that)."""
    if isinstance(value, list):
        return [_plain_shared(item) for item in value]
    entry = _shared(value) if dataclasses.is_dataclass(value) else None
    if entry is None:
        return plain(value)
    if entry[1] is None:
        entry[1] = plain(value)
    return dict(entry[1])


def _load_section(schema, node, where: str):
    defaults = None if schema is Scenario or schema is PushConfig else getattr(_DEFAULT, where)
    return load_typed(schema, node, where=where, error=ScenarioError, defaults=defaults)


_DEFAULT = Scenario()  # the sections' defaults (never changed: `load_typed` types over a copy)


def _contact(node) -> ContactConfig:
    """The `contact` section, each body loaded on its own (an error names its index)."""
    if not isinstance(node, dict):
        raise scenario_error("contact", f"expected a mapping, got {type(node).__name__}")
    rest = {key: value for key, value in node.items() if key != "bodies"}
    contact = load_typed(ContactConfig, rest, where="contact", error=ScenarioError)
    bodies = node.get("bodies", [])
    if not isinstance(bodies, list):
        raise scenario_error("contact.bodies", f"expected a list of bodies, got {type(bodies).__name__}")
    contact.bodies = [load_typed(ContactBody, body, where=f"contact.bodies[{i}]", error=ScenarioError)
                      for i, body in enumerate(bodies)]  # fmt: skip
    return contact


@functools.lru_cache(maxsize=16)
def _parsed(text: str, source: str):
    return parse_yaml(text, source=source, error=ScenarioError)


def loads_scenario(text: str, *, source: str = "<string>", overrides=()) -> Scenario:
    """Parse and validate scenario YAML text; `source` names it in errors; `overrides` are
    ``PATH=VALUE`` strings applied first (`kernel_drake.sim.overrides`).

    When `source` is the path of an existing file, a relative `arm.model` resolves against that
    file's folder (as `load_scenario` does); otherwise against the working directory. A model
    given as a URI (``package://…``) is left to the arm's loader.
    """
    return _loads(text, source, overrides, share=False)


def resolve_shared(text: str, *, source: str, overrides=()) -> Scenario:
    """`loads_scenario`, its sections shared with the other scenarios resolved from the same YAML
    (not copied): for reading only, as a study's expansion does for thousands of points (its key,
    `as_dict`); never change it, never hand it on."""
    return _loads(text, source, overrides, share=True)


def _override_of(message: str, overrides) -> str | None:
    """The last of `overrides` (``PATH=VALUE``) that sets the field an error `message` names, or None."""
    field = message.split(": ", 1)[0]
    for override in reversed(list(overrides)):
        path = override.split("=", 1)[0].strip()
        if path and (field == path or field.startswith((f"{path}.", f"{path}["))):
            return override
    return None


@contextlib.contextmanager
def _blamed_on_overrides(source: str, overrides):
    """Inside: an error of a field that an override sets names the ``--set`` argument, not the file
    (``--set kernel.period_s=-1: kernel.period_s: must be > 0``)."""
    try:
        yield
    except ConfigError as error:
        culprit = _override_of(error.message, overrides) if error.source in (None, source) else None
        if culprit is not None:
            error.source = set_argument(culprit)
        raise


def _loads(text: str, source: str, overrides, *, share: bool) -> Scenario:
    if overrides:
        with _blamed_on_overrides(source, overrides):
            return _resolved(text, source, overrides, share=share)
    return _resolved(text, source, overrides, share=share)


def _resolved(text: str, source: str, overrides, *, share: bool) -> Scenario:
    tree = _parsed(text, source)  # never changed: the overrides copy what they change
    with attached(source):
        if overrides:
            tree = apply_overrides(tree, list(overrides), schema=Scenario)
        scenario = _typed(tree, share)
    scenario.source = source
    if share:  # its sections' types were checked when they were typed (`_section_once`), the contact's here
        with attached(source):
            if _shared(scenario.contact) is None:  # typed here, not shared
                check_types(scenario.contact, where="contact", error=ScenarioError)
            scenario._validate_fields()
    else:
        scenario.validate()
    model = scenario.arm.model
    if model and "://" not in model and not Path(model).is_absolute() and Path(source).is_file():
        resolved = str((Path(source).resolve().parent / model).resolve())
        scenario.arm = dataclasses.replace(scenario.arm, model=resolved)  # a shared section is not changed
    return scenario


def load_scenario(path, *, overrides=()) -> Scenario:
    """Read and validate a scenario file (with `overrides`, ``PATH=VALUE`` strings, applied).
    Raises ScenarioError("<file>: <field>: <reason>")."""
    return loads_scenario(read_text(path, error=ScenarioError), source=str(path), overrides=overrides)


def as_dict(scenario: Scenario) -> dict:
    """Plain dict of a scenario (for summaries)."""
    d = {f.name: None if f.name in ("simulator", "plant") else _plain_shared(getattr(scenario, f.name))
         for f in dataclasses.fields(scenario)}  # fmt: skip
    if scenario.hardware.is_ideal():  # the ideal arm: as before the section existed (same study keys)
        del d["hardware"]
    d["simulator"] = {
        k: getattr(scenario.simulator, k)
        for k in ("integration_scheme", "max_step_size", "accuracy", "use_error_control")
    }
    if not scenario.drilling.enabled:  # an optional section, off: absent (summaries as before it existed)
        del d["drilling"]
    if not scenario.contact.enabled:
        del d["contact"]
    if not scenario.task.enabled:
        del d["task"]
    if plant_fields(scenario.plant) == plant_fields(_default_plant()):
        del d["plant"]
    else:
        d["plant"] = plant_fields(scenario.plant)
    _drop_defaults(d["arm"], ArmConfig, ("start_at", "start_force_N", "start_point_m"))
    _drop_defaults(d["kernel"], KernelConfig, ("planned",))
    _drop_defaults(d["servo"], ServoConfig, ("damping_feedforward", "friction_feedforward"))
    return d


@functools.cache
def _defaults_dict(schema) -> dict:
    return plain(schema())


def _drop_defaults(section: dict, schema, names) -> None:
    """Leave out of `section` the optional fields `names` that hold their defaults, so a scenario
    that does not use them has the summary (and the study key) it had before they existed."""
    default = _defaults_dict(schema)
    for name in names:
        if section.get(name) == default[name]:
            del section[name]
