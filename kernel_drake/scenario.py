"""A scenario: what to simulate, as dataclasses loaded with pydrake's `yaml_load_typed`.

A scenario file says *what* (start configuration, kernel law, re-anchoring, gains, sensor,
pushes, duration); `kernel_drake.diagram` says *how* it is wired. Unknown keys are errors.
`load_scenario(path)` returns a validated `Scenario` or raises `ScenarioError`, whose message
is one line: ``<file>: <field>: <reason>``.
"""


import dataclasses
import math
import re
import typing
from dataclasses import dataclass, field
from pathlib import Path

import yaml
from pydrake.common.yaml import yaml_load_typed
from pydrake.systems.analysis import SimulatorConfig

from kernel_drake.arm import PAPER_START_Q_RAD

# The one calibrated number (issue: reproduce the paper): the q7 rate that makes the single
# kernel trajectory's theoretical orientation error at 3 s equal the paper's 0.1846 rad.
# `scripts/calibrate_rate.py` recomputes it.
CALIBRATED_Q7_RATE_RAD_PER_S = 0.25876

ANCHOR_SOURCES = ("planned", "measured", "projected")
PUSH_DIRECTIONS = ("frontal", "below", "left", "vector")
FEEDFORWARD_FRAMES = ("sensor_frame", "last_link", "none")


class ScenarioError(ValueError):
    """A scenario that cannot be run; the message names the file, the field and the reason."""


@dataclass
class ArmConfig:
    """The arm and where it starts."""

    model: str = ""  # URDF/SDFormat path, relative to the scenario file; "" = the paper's arm
    tool_frame: str = "tool"
    base_frame: str = ""  # "" = the model's root body
    q0_rad: list[float] = field(default_factory=lambda: list(PAPER_START_Q_RAD))


@dataclass
class KernelConfig:
    """The kernel trajectory (paper section 3): a linear law on the independent joints."""

    independent_joints: list[str] = field(default_factory=lambda: ["joint7"])
    rate_rad_per_s: list[float] = field(default_factory=lambda: [CALIBRATED_Q7_RATE_RAD_PER_S])
    # Re-anchoring ("updating A and L") period; 0 = one kernel trajectory for the whole run.
    period_s: float = 0.0
    # planned: the new anchor is the desired configuration (trajectories generated in advance);
    # measured: the measured configuration; projected: the desired one plus the part of the
    # measured deflection that lies in SF_0.
    anchor: str = "planned"
    # Hold the self-motion at an anchor where the Jacobian's smallest singular value is below this.
    min_singular_value: float = 0.01
    # Stop the self-motion this far short of a joint position limit.
    limit_margin_rad: float = 0.05
    # Gauss-Newton steps pulling each new anchor back onto the reference tool pose (0 = off).
    manifold_iterations: int = 0
    # Direction of each segment: at its anchor (euler: the paper's rule) or at its predicted midpoint.
    integration: str = "euler"
    # Online anchors only: integral feedback of the measured tool pose error into the anchors (1/s).
    pose_feedback_gain_per_s: float = 0.0
    # kernel: the paper's kernel trajectories; pseudoinverse: the conventional method (J⁺ task
    # feedback plus null-space self-motion, every servo sample; see kernel_drake.baselines).
    method: str = "kernel"
    task_gain_per_s: float = 20.0  # pseudoinverse only: K_task
    feedback: str = "desired"  # pseudoinverse only: pose error of the desired or the measured joints


@dataclass
class ServoConfig:
    """Servo control with standard corrections, eqs. (6)-(8); see `kernel_drake.servo`."""

    period_s: float = 0.001  # sample period of the servo; 0 = continuous-time servo
    bandwidth_rad_per_s: float = 40.0  # K1 = ω², K2 = 2ζω (1/s², 1/s)
    damping_ratio: float = 1.0
    correction_gain: float = -1.0  # K of eq. (7), dimensionless; 0 switches the corrections off
    m1_per_s2: float = 1600.0  # M1 of V = M1 Δq + M2 Δq̇ + M3 Δq̈
    m2_per_s: float = 80.0
    m3: float = 0.0
    gravity_compensation: bool = True
    # N(q, F_ext) of eq. (8) from the sensor, through the Jacobian of: sensor_frame (the paper;
    # joint 7, beyond the sensor, gets none), last_link (joint 7 too), or none.
    force_feedforward: str = "sensor_frame"
    # Stiffness (and damping, by its square root) along SF_0 relative to across it: 1 = uniform,
    # below 1 the servo yields along the kernel, where a deflection does not move the tool.
    null_space_stiffness_ratio: float = 1.0


@dataclass
class SensorConfig:
    """The 6-axis force/torque sensor between the 6th and the 7th body."""

    period_s: float = 0.001  # sample period
    cutoff_hz: float = 200.0  # first-order low-pass; 0 = none
    tare: bool = True  # remove the weight of the bodies beyond the sensor
    # Six values each, torque (N·m) then force (N), in the sensor frame; [] = none.
    bias: list[float] = field(default_factory=list)
    noise_std: list[float] = field(default_factory=list)
    range: list[float] = field(default_factory=list)
    # "" (none), "stuck" (the reading freezes) or "dropout" (it reads zero), over [start, end) s.
    fault: str = ""
    fault_window_s: list[float] = field(default_factory=list)


@dataclass
class PushConfig:
    """A push on the last link: a trapezoidal force profile along a fixed world direction."""

    direction: str = "frontal"  # frontal (-x), below (+z), left (-y), or vector
    vector: list[float] = field(default_factory=list)  # world direction when direction = vector
    peak_N: float = 10.0
    start_s: float = 0.5
    rise_s: float = 0.3
    hold_s: float = 1.5
    fall_s: float = 0.3
    point_m: list[float] = field(default_factory=lambda: [0.1, 0.0, 0.0])  # in the last link's frame


def _default_simulator() -> SimulatorConfig:
    # Fixed-step RK2 at the servo period: between samples the plant sees held torques and is not
    # stiff; against an RK5 run at accuracy 1e-10 this errs by ≤ 4e-7 rad in q and in the
    # orientation error, ≤ 1e-7 m in position (frontal-push run; scripts/benchmark.py).
    return SimulatorConfig(integration_scheme="runge_kutta2", max_step_size=0.001,
                           use_error_control=False)


@dataclass
class Scenario:
    """One simulation run."""

    name: str = ""
    description: str = ""
    duration_s: float = 3.0
    arm: ArmConfig = field(default_factory=ArmConfig)
    kernel: KernelConfig = field(default_factory=KernelConfig)
    servo: ServoConfig = field(default_factory=ServoConfig)
    sensor: SensorConfig = field(default_factory=SensorConfig)
    pushes: list[PushConfig] = field(default_factory=list)
    simulator: SimulatorConfig = field(default_factory=_default_simulator)
    log_period_s: float = 0.005
    random_seed: int = 0


def load_scenario(path) -> Scenario:
    """Read and validate a scenario file. Raises ScenarioError("<file>: <field>: <reason>")."""
    path = Path(path)
    if not path.exists():
        raise ScenarioError(f"{path}: file not found")
    if not path.is_file():
        raise ScenarioError(f"{path}: not a file")
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as error:
        raise ScenarioError(f"{path}: cannot read: {error}") from None
    return loads_scenario(text, source=str(path))


def loads_scenario(text: str, *, source: str = "<string>") -> Scenario:
    """Parse and validate scenario YAML text; `source` names it in errors.

    When `source` is the path of an existing file, a relative `arm.model` resolves against that
    file's folder (as `load_scenario` does); otherwise against the working directory.
    """
    try:
        tree = yaml.safe_load(text)
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        where = f"line {mark.line + 1}: " if mark is not None else ""
        raise ScenarioError(f"{source}: {where}not valid YAML ({getattr(error, 'problem', None) or error})") from None
    if tree is None:
        tree = {}
    _check_shape(tree, Scenario, "", source)
    scenario = yaml_load_typed(schema=Scenario, data=text, defaults=Scenario()) if tree else Scenario()
    validate(scenario, source=source)
    if scenario.arm.model and not Path(scenario.arm.model).is_absolute() and Path(source).is_file():
        scenario.arm.model = str((Path(source).resolve().parent / scenario.arm.model).resolve())
    return scenario


def _fields(schema) -> dict:
    if dataclasses.is_dataclass(schema):
        hints = typing.get_type_hints(schema)
        return {f.name: hints[f.name] for f in dataclasses.fields(schema)}
    return {f.name: f.type for f in schema.__fields__}  # a Drake config type (e.g. SimulatorConfig)


def _is_float_text(node) -> bool:
    try:
        return isinstance(node, str) and bool(re.fullmatch(r"[-+]?[0-9.]+[eE][-+]?[0-9]+", node)) and float(node) == float(node)
    except ValueError:
        return False


def _check_shape(node, schema, path: str, source: str) -> None:
    """The YAML tree has only known fields, each of its schema's shape (before Drake loads it)."""
    name = path or "<root>"
    if dataclasses.is_dataclass(schema) or hasattr(schema, "__fields__"):
        if not isinstance(node, dict):
            raise _field_error(source, name, f"expected a mapping, got {type(node).__name__}")
        fields = _fields(schema)
        for key, value in node.items():
            child = f"{path}.{key}" if path else str(key)
            if key not in fields:
                raise _field_error(source, child, "unknown field")
            _check_shape(value, fields[key], child, source)
        return
    if typing.get_origin(schema) is list:
        if not isinstance(node, list):
            raise _field_error(source, name, f"expected a list, got {type(node).__name__}")
        (item,) = typing.get_args(schema)
        for i, value in enumerate(node):
            _check_shape(value, item, f"{path}[{i}]", source)
        return
    ok = {
        # PyYAML reads "1e-6" (no dot) as a string; Drake's loader takes it as a float, so do we.
        float: (isinstance(node, (int, float)) and not isinstance(node, bool)) or _is_float_text(node),
        int: isinstance(node, int) and not isinstance(node, bool),
        bool: isinstance(node, bool),
        str: isinstance(node, str),
    }[schema]
    if not ok:
        raise _field_error(source, name, f"expected {schema.__name__}, got {node!r}")


def _field_error(source: str, name: str, reason: str) -> ScenarioError:
    return ScenarioError(f"{source}: {name}: {reason}")


# No field means anything beyond this magnitude; it also keeps products of gains finite.
MAX_MAGNITUDE = 1e12


def _check_number(source, name, value, *, positive=False, non_negative=False):
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _field_error(source, name, f"expected a number, got {value!r}")
    if not math.isfinite(value):
        raise _field_error(source, name, f"must be finite, got {value!r}")
    if abs(value) > MAX_MAGNITUDE:
        raise _field_error(source, name, f"{value:g} is beyond ±{MAX_MAGNITUDE:g}")
    if positive and value <= 0:
        raise _field_error(source, name, f"must be positive, got {value!r}")
    if non_negative and value < 0:
        raise _field_error(source, name, f"must not be negative, got {value!r}")


def _check_list(source, name, values, *, length=None, allow_empty=False):
    if allow_empty and len(values) == 0:
        return
    if length is not None and len(values) != length:
        raise _field_error(source, name, f"expected {length} values, got {len(values)}")
    for i, v in enumerate(values):
        _check_number(source, f"{name}[{i}]", v)


# Bounds that keep every accepted scenario finite in time and memory (use the API beyond them).
MAX_SAMPLES = 1_000_000  # servo, sensor and log samples per run
MIN_PERIOD_S = 1e-5


def validate(scenario: Scenario, *, source: str = "<scenario>") -> None:
    """Check every field that does not need the arm model (that is checked when building)."""
    s = scenario
    _check_number(source, "duration_s", s.duration_s, positive=True)
    if not 0 <= s.random_seed < 2**32:
        raise _field_error(source, "random_seed", f"must be in [0, 2^32), got {s.random_seed}")
    _check_number(source, "log_period_s", s.log_period_s, positive=True)
    if s.log_period_s > s.duration_s:
        raise _field_error(source, "log_period_s", "longer than duration_s")
    for name, period in (("log_period_s", s.log_period_s), ("servo.period_s", s.servo.period_s),
                         ("sensor.period_s", s.sensor.period_s), ("kernel.period_s", s.kernel.period_s)):
        if isinstance(period, (int, float)) and math.isfinite(period) and period > 0:
            if period < MIN_PERIOD_S:
                raise _field_error(source, name, f"{period:g} s is below {MIN_PERIOD_S:g} s")
            if math.isfinite(s.duration_s) and s.duration_s / period > MAX_SAMPLES:
                raise _field_error(source, name, f"duration_s / {name} = {s.duration_s / period:.3g} samples "
                                   f"exceeds {MAX_SAMPLES:,} (a shorter run or a longer period)")
    _check_list(source, "arm.q0_rad", s.arm.q0_rad)
    if not s.arm.tool_frame:
        raise _field_error(source, "arm.tool_frame", "must not be empty")

    k = s.kernel
    if k.anchor not in ANCHOR_SOURCES:
        raise _field_error(source, "kernel.anchor", f"unknown anchor source {k.anchor!r}; one of {', '.join(ANCHOR_SOURCES)}")
    if not k.independent_joints:
        raise _field_error(source, "kernel.independent_joints", "name at least one joint")
    if len(set(k.independent_joints)) != len(k.independent_joints):
        raise _field_error(source, "kernel.independent_joints", "a joint is named twice")
    _check_list(source, "kernel.rate_rad_per_s", k.rate_rad_per_s, length=len(k.independent_joints))
    _check_number(source, "kernel.period_s", k.period_s, non_negative=True)
    _check_number(source, "kernel.min_singular_value", k.min_singular_value, non_negative=True)
    _check_number(source, "kernel.limit_margin_rad", k.limit_margin_rad, non_negative=True)
    if k.method not in ("kernel", "pseudoinverse"):
        raise _field_error(source, "kernel.method", f"unknown {k.method!r}; one of kernel, pseudoinverse")
    if k.feedback not in ("desired", "measured"):
        raise _field_error(source, "kernel.feedback", f"unknown {k.feedback!r}; one of desired, measured")
    _check_number(source, "kernel.task_gain_per_s", k.task_gain_per_s, non_negative=True)
    _check_number(source, "kernel.pose_feedback_gain_per_s", k.pose_feedback_gain_per_s, non_negative=True)
    if k.pose_feedback_gain_per_s and (k.anchor == "planned" or k.period_s == 0):
        raise _field_error(source, "kernel.pose_feedback_gain_per_s", "needs online anchors (measured or projected, period_s > 0)")
    if k.pose_feedback_gain_per_s * k.period_s >= 1.0:
        raise _field_error(source, "kernel.pose_feedback_gain_per_s", "gain × period must be below 1 for a stable correction")
    if k.method == "pseudoinverse":
        if k.period_s != 0:
            raise _field_error(source, "kernel.period_s", "not used by method pseudoinverse (it steps every servo sample); leave it 0")
        if s.servo.period_s == 0:
            raise _field_error(source, "kernel.method", "pseudoinverse steps at the servo period: servo.period_s must be positive")
        if k.task_gain_per_s * s.servo.period_s >= 1.0:
            raise _field_error(source, "kernel.task_gain_per_s", "K_task × servo period must be below 1 for a stable step")
    if k.integration not in ("euler", "midpoint"):
        raise _field_error(source, "kernel.integration", f"unknown {k.integration!r}; one of euler, midpoint")
    if k.integration == "midpoint" and k.period_s == 0:
        raise _field_error(source, "kernel.integration", "midpoint needs re-anchoring (kernel.period_s > 0)")
    if not 0 <= k.manifold_iterations <= 10:
        raise _field_error(source, "kernel.manifold_iterations", f"must be 0 to 10, got {k.manifold_iterations}")

    v = s.servo
    if v.force_feedforward not in FEEDFORWARD_FRAMES:
        raise _field_error(source, "servo.force_feedforward",
                           f"unknown {v.force_feedforward!r}; one of {', '.join(FEEDFORWARD_FRAMES)}")
    _check_number(source, "servo.period_s", v.period_s, non_negative=True)
    _check_number(source, "servo.bandwidth_rad_per_s", v.bandwidth_rad_per_s, positive=True)
    _check_number(source, "servo.damping_ratio", v.damping_ratio, positive=True)
    for name in ("correction_gain", "m1_per_s2", "m2_per_s", "m3"):
        _check_number(source, f"servo.{name}", getattr(v, name))
    _check_number(source, "servo.null_space_stiffness_ratio", v.null_space_stiffness_ratio, positive=True)
    if v.null_space_stiffness_ratio > 1:
        raise _field_error(source, "servo.null_space_stiffness_ratio", "must be in (0, 1]")
    K1, K2 = v.bandwidth_rad_per_s**2, 2.0 * v.damping_ratio * v.bandwidth_rad_per_s
    K = v.correction_gain
    # The correction dynamics (eq. 7 with V fed back) is s²(1 − K M3) + s(K2 − K M2) + (K1 − K M1).
    for coef, what in ((1 - K * v.m3, "1 - K*M3"), (K2 - K * v.m2_per_s, "K2 - K*M2"), (K1 - K * v.m1_per_s2, "K1 - K*M1")):
        if coef <= 0:
            raise _field_error(source, "servo.correction_gain",
                               f"unstable corrections: {what} = {coef:.4g} must be positive (K = {K}, eq. 7)")
    if v.period_s > 0 and v.bandwidth_rad_per_s * v.period_s > 0.5:
        raise _field_error(source, "servo.bandwidth_rad_per_s",
                           f"bandwidth × period = {v.bandwidth_rad_per_s * v.period_s:.3g} > 0.5: too fast for the sample rate")
    if v.period_s == 0 and v.m3 != 0:
        raise _field_error(source, "servo.m3", "a continuous-time servo (period_s = 0) has no sampled Δq̈; set m3 to 0")
    if k.anchor != "planned" and k.period_s > 0 and v.period_s > 0:
        ratio = k.period_s / v.period_s
        if abs(ratio - round(ratio)) > 1e-6 or round(ratio) < 1:
            raise _field_error(source, "kernel.period_s",
                               f"online anchors need a whole number of servo samples (period_s / servo.period_s = {ratio:.6g})")

    c = s.sensor
    _check_number(source, "sensor.period_s", c.period_s, positive=True)
    _check_number(source, "sensor.cutoff_hz", c.cutoff_hz, non_negative=True)
    for name in ("bias", "noise_std", "range"):
        _check_list(source, f"sensor.{name}", getattr(c, name), length=6, allow_empty=True)
    if any(x < 0 for x in c.noise_std):
        raise _field_error(source, "sensor.noise_std", "must not be negative")
    if any(x <= 0 for x in c.range):
        raise _field_error(source, "sensor.range", "must be positive")
    if c.fault not in ("", "stuck", "dropout"):
        raise _field_error(source, "sensor.fault", f"unknown fault {c.fault!r}; one of stuck, dropout")
    if c.fault:
        _check_list(source, "sensor.fault_window_s", c.fault_window_s, length=2)
        if not 0 <= c.fault_window_s[0] < c.fault_window_s[1]:
            raise _field_error(source, "sensor.fault_window_s", "needs 0 <= start < end")
    elif c.fault_window_s:
        raise _field_error(source, "sensor.fault_window_s", "only with a sensor.fault")

    for i, p in enumerate(s.pushes):
        name = f"pushes[{i}]"
        if p.direction not in PUSH_DIRECTIONS:
            raise _field_error(source, f"{name}.direction", f"unknown push {p.direction!r}; one of {', '.join(PUSH_DIRECTIONS)}")
        if p.direction == "vector":
            _check_list(source, f"{name}.vector", p.vector, length=3)
            if math.hypot(*p.vector) == 0:
                raise _field_error(source, f"{name}.vector", "must not be zero")
        elif p.vector:
            raise _field_error(source, f"{name}.vector", f"only with direction: vector (got direction: {p.direction})")
        _check_number(source, f"{name}.peak_N", p.peak_N, non_negative=True)
        for t in ("start_s", "rise_s", "hold_s", "fall_s"):
            _check_number(source, f"{name}.{t}", getattr(p, t), non_negative=True)
        _check_list(source, f"{name}.point_m", p.point_m, length=3)

    sim = s.simulator
    _check_number(source, "simulator.max_step_size", sim.max_step_size, positive=True)
    if sim.max_step_size < 1e-6:
        raise _field_error(source, "simulator.max_step_size", f"{sim.max_step_size:g} s is below 1e-6 s")
    if not sim.use_error_control and s.duration_s / sim.max_step_size > 10 * MAX_SAMPLES:
        raise _field_error(source, "simulator.max_step_size", "too many fixed steps for duration_s")
    if not 1e-12 <= sim.accuracy <= 1.0:
        raise _field_error(source, "simulator.accuracy", f"must be in [1e-12, 1], got {sim.accuracy:g}")
    _check_number(source, "simulator.start_time", sim.start_time)
    if sim.start_time != 0.0:
        raise _field_error(source, "simulator.start_time", "runs start at 0 s")
    _check_number(source, "simulator.target_realtime_rate", sim.target_realtime_rate, non_negative=True)
    if sim.target_realtime_rate and not 0.1 <= sim.target_realtime_rate <= 1000:
        raise _field_error(source, "simulator.target_realtime_rate", "0 (as fast as possible) or 0.1 to 1000")
    _check_number(source, "simulator.accuracy", sim.accuracy, positive=True)
    if sim.integration_scheme not in ("runge_kutta2", "runge_kutta3", "runge_kutta5", "radau3",
                                      "implicit_euler", "semi_explicit_euler", "explicit_euler",
                                      "bogacki_shampine3", "velocity_implicit_euler", "radau1"):
        raise _field_error(source, "simulator.integration_scheme",
                           f"{sim.integration_scheme!r} is not supported here (CENIC reports reaction forces wrong)")


def as_dict(scenario: Scenario) -> dict:
    """Plain dict of a scenario (for summaries)."""
    d = dataclasses.asdict(dataclasses.replace(scenario, simulator=None))
    sim = scenario.simulator
    d["simulator"] = {k: getattr(sim, k) for k in ("integration_scheme", "max_step_size", "accuracy", "use_error_control")}
    return d
