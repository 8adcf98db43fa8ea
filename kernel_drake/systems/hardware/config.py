"""The `hardware:` section of a scenario: the imperfections a real arm has, every one off by default.

Each sub-section's defaults are the ideal arm (the servo's model is the plant, the sensor, the
drives and the encoders are perfect), so a scenario without `hardware:` simulates exactly what it
did before. The physics lives in one module per imperfection:

* ``model_error`` — the servo's internal model (gravity, Ī, Jacobians, feedforward) is a perturbed
  copy of the arm, and an unmodelled payload sits on the tool body (`kernel_drake.systems.hardware.model_error`);
* ``friction`` — Coulomb + Stribeck + viscous joint friction, tanh-regularised (`kernel_drake.systems.hardware.friction`);
* ``sensor`` — F/T latency, bias drift, noise, quantisation after the ideal sensor's reading (`kernel_drake.systems.hardware.sensor_imperfections`);
* ``actuators`` — torque command delay, first-order lag, quantisation (`kernel_drake.systems.hardware.actuators`);
* ``encoders`` — quantised joint angles, velocities from their differences (`kernel_drake.systems.hardware.encoders`).

``profile: realistic`` (with ``seed``) draws every magnitude from published ranges for this arm
class (`kernel_drake.systems.hardware.profile`; the table with sources is in models/README.md); ``only``
restricts a profile to some parts (the one-at-a-time ablation). A profile and explicit fields do
not mix (one says where a number comes from).
"""

import math
from dataclasses import dataclass, field, fields

from kernel_drake.config import scenario_choice, scenario_error, scenario_number, scenario_numbers

PROFILES = ("", "realistic")
PARTS = ("model_error", "friction", "sensor", "actuators", "encoders")
MAX_LATENCY_SAMPLES = 100
# A quantisation step is 0 (none) or at least this (N·m, N, rad): y / step stays far from overflow for
# any value within ±1e12, and a step below it rounds nothing a double can hold anyway.
MIN_RESOLUTION = 1e-9


@dataclass
class ModelErrorConfig:
    """The servo's model of the arm against the true plant (relative errors are fractions)."""

    mass_error_bound: float = 0.0  # each link's mass × (1 + u), u ~ U(−b, b), seeded; 0 = exact
    com_error_bound_m: float = 0.0  # each link's centre of mass moved uniformly within a ball of this radius (m)
    inertia_error_bound: float = 0.0  # each link's central rotational inertia × (1 + u), u ~ U(−b, b)
    # Explicit relative mass errors by link name (replace the draw for those links): {link5: 0.2}
    mass_error: dict[str, float] = field(default_factory=dict)
    payload_kg: float = 0.0  # a point mass on the tool body, in the true plant only (kg)
    payload_point_m: list[float] = field(default_factory=list)  # its position in the tool frame (m); [] = origin

    def validate(self) -> None:
        """Check every field of the `hardware.model_error` section; raises ScenarioError naming the field."""
        p = "hardware.model_error"
        for name, top in (("mass_error_bound", 0.9), ("inertia_error_bound", 0.9), ("com_error_bound_m", 0.1)):
            value = getattr(self, name)
            scenario_number(f"{p}.{name}", value, non_negative=True)
            if value > top:
                raise scenario_error(f"{p}.{name}", f"{value:g} is beyond {top:g} (keeps the model physical)")
        for link, error in self.mass_error.items():
            scenario_number(f"{p}.mass_error.{link}", error)
            if not -0.9 <= error <= 10.0:
                raise scenario_error(f"{p}.mass_error.{link}", f"{error:g} is outside [-0.9, 10]")
        scenario_number(f"{p}.payload_kg", self.payload_kg, non_negative=True)
        if self.payload_kg > 100:
            raise scenario_error(f"{p}.payload_kg", f"{self.payload_kg:g} kg is beyond 100 kg")
        scenario_numbers(f"{p}.payload_point_m", self.payload_point_m, length=3, allow_empty=True)
        if any(abs(x) > 2.0 for x in self.payload_point_m):
            raise scenario_error(f"{p}.payload_point_m", "beyond 2 m from the tool frame")


@dataclass
class FrictionConfig:
    """Joint friction, joint side, per joint (lists of n; [] = none):
    τ_f = −(F_c + F_s·exp(−(q̇/v_s)²))·tanh(q̇/ε) − b·q̇ (N·m), on top of the model's joint damping."""

    coulomb_Nm: list[float] = field(default_factory=list)  # F_c, kinetic (Coulomb) level (N·m)
    stribeck_Nm: list[float] = field(default_factory=list)  # F_s, breakaway excess over F_c (N·m)
    stribeck_velocity_rad_per_s: float = 0.05  # v_s (rad/s)
    viscous_Nm_s_per_rad: list[float] = field(default_factory=list)  # b (N·m·s/rad)
    # ε of the tanh (rad/s): 0 = the smallest the integrator step allows (2·(F_c+F_s)·h/Ī ≤ 1).
    smoothing_velocity_rad_per_s: float = 0.0

    def validate(self) -> None:
        """Check every field of the `hardware.friction` section; raises ScenarioError naming the field."""
        p = "hardware.friction"
        for name in ("coulomb_Nm", "stribeck_Nm", "viscous_Nm_s_per_rad"):
            values = getattr(self, name)
            scenario_numbers(f"{p}.{name}", values, allow_empty=True)
            if any(v < 0 for v in values):
                raise scenario_error(f"{p}.{name}", "must not be negative")
        if self.stribeck_Nm and not self.coulomb_Nm:
            raise scenario_error(f"{p}.stribeck_Nm", "needs coulomb_Nm")
        scenario_number(f"{p}.stribeck_velocity_rad_per_s", self.stribeck_velocity_rad_per_s, positive=True)
        scenario_number(f"{p}.smoothing_velocity_rad_per_s", self.smoothing_velocity_rad_per_s,
                        non_negative=True)  # fmt: skip

    def is_ideal(self) -> bool:
        """True when this part adds nothing to the ideal arm."""
        return not (any(self.coulomb_Nm) or any(self.stribeck_Nm) or any(self.viscous_Nm_s_per_rad))


def _check_steps(name: str, steps) -> None:
    """Quantisation steps: each 0 (none) or at least MIN_RESOLUTION."""
    small = [v for v in steps if 0 < v < MIN_RESOLUTION]
    if small:
        raise scenario_error(name, f"a step is 0 (none) or at least {MIN_RESOLUTION:g}, got {small[0]:g}")


def _check_samples(name: str, value) -> None:
    """A delay in whole samples, 0 to MAX_LATENCY_SAMPLES."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise scenario_error(name, "expected a whole number of samples")
    if not 0 <= value <= MAX_LATENCY_SAMPLES:
        raise scenario_error(name, f"must be in [0, {MAX_LATENCY_SAMPLES}]")


@dataclass
class SensorImperfectionsConfig:
    """The F/T sensor beyond `sensor:` (six values: torque N·m, then force N, sensor frame; [] = none)."""

    latency_samples: int = 0  # the reading the servo gets is this many sensor samples old
    bias_drift_per_sqrt_s: list[float] = field(default_factory=list)  # random-walk σ (per √s), seeded
    noise_std: list[float] = field(default_factory=list)  # white noise σ added per sample, seeded
    resolution: list[float] = field(default_factory=list)  # quantisation step of the reading

    def validate(self) -> None:
        """Check every field of the `hardware.sensor` section; raises ScenarioError naming the field."""
        p = "hardware.sensor"
        _check_samples(f"{p}.latency_samples", self.latency_samples)
        for name in ("bias_drift_per_sqrt_s", "noise_std", "resolution"):
            values = getattr(self, name)
            scenario_numbers(f"{p}.{name}", values, length=6, allow_empty=True)
            if any(v < 0 for v in values):
                raise scenario_error(f"{p}.{name}", "must not be negative")
        _check_steps(f"{p}.resolution", self.resolution)

    def is_ideal(self) -> bool:
        """True when this part adds nothing to the ideal arm."""
        return not (self.latency_samples or any(self.bias_drift_per_sqrt_s) or any(self.noise_std)
                    or any(self.resolution))  # fmt: skip


@dataclass
class ActuatorConfig:
    """The drives between the servo's torque command and the joint (per joint lists of n; [] = none)."""

    delay_samples: int = 0  # the command reaches the drive this many servo samples late
    time_constant_s: float = 0.0  # first-order lag of the torque (current loop), exact under the held command (s)
    torque_resolution_Nm: list[float] = field(default_factory=list)  # quantisation step of the command (N·m)

    def validate(self) -> None:
        """Check every field of the `hardware.actuators` section; raises ScenarioError naming the field."""
        p = "hardware.actuators"
        _check_samples(f"{p}.delay_samples", self.delay_samples)
        scenario_number(f"{p}.time_constant_s", self.time_constant_s, non_negative=True)
        if self.time_constant_s > 1.0:
            raise scenario_error(f"{p}.time_constant_s", f"{self.time_constant_s:g} s is beyond 1 s")
        scenario_numbers(f"{p}.torque_resolution_Nm", self.torque_resolution_Nm, allow_empty=True)
        if any(v < 0 for v in self.torque_resolution_Nm):
            raise scenario_error(f"{p}.torque_resolution_Nm", "must not be negative")
        _check_steps(f"{p}.torque_resolution_Nm", self.torque_resolution_Nm)

    def is_ideal(self) -> bool:
        """True when this part adds nothing to the ideal arm."""
        return not (self.delay_samples or self.time_constant_s or any(self.torque_resolution_Nm))


@dataclass
class EncoderConfig:
    """Joint encoders (joint side): q quantised, q̇ = backward difference of the counts per servo sample."""

    counts_per_revolution: list[float] = field(default_factory=list)  # per joint; [] = the true state

    def validate(self) -> None:
        """Check every field of the `hardware.encoders` section; raises ScenarioError naming the field."""
        p = "hardware.encoders.counts_per_revolution"
        scenario_numbers(p, self.counts_per_revolution, allow_empty=True)
        if any(c < 4 or c != int(c) for c in self.counts_per_revolution):
            raise scenario_error(p, "whole numbers of counts, at least 4")
        if any(2 * math.pi / c < MIN_RESOLUTION for c in self.counts_per_revolution):
            raise scenario_error(
                p, f"at most {2 * math.pi / MIN_RESOLUTION:.3g} counts (a step of at least {MIN_RESOLUTION:g} rad)"
            )

    def is_ideal(self) -> bool:
        """True when this part adds nothing to the ideal arm."""
        return not self.counts_per_revolution


@dataclass
class HardwareConfig:
    """Imperfections of the real arm (`kernel_drake.systems.hardware.config`); the defaults are the ideal arm."""

    profile: str = ""  # "" (the explicit fields below) | "realistic" (models/README.md, "Realistic hardware")
    seed: int = 0  # the draws of the profile and of the model error bounds
    only: list[str] = field(default_factory=list)  # with a profile: only these parts of it ([] = all)
    # With a profile: every magnitude × scale (counts ÷ scale), for "how large would it have to be"; 1 = the profile
    scale: float = 1.0
    model_error: ModelErrorConfig = field(default_factory=ModelErrorConfig)
    friction: FrictionConfig = field(default_factory=FrictionConfig)
    sensor: SensorImperfectionsConfig = field(default_factory=SensorImperfectionsConfig)
    actuators: ActuatorConfig = field(default_factory=ActuatorConfig)
    encoders: EncoderConfig = field(default_factory=EncoderConfig)

    def validate(self) -> None:
        """Check every field of the `hardware` section, its parts too; raises ScenarioError naming the field."""
        scenario_choice("hardware.profile", self.profile, PROFILES)
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or not 0 <= self.seed < 2**32:
            raise scenario_error("hardware.seed", f"must be a whole number in [0, 2^32), got {self.seed!r}")
        for i, part in enumerate(self.only):
            scenario_choice(f"hardware.only[{i}]", part, PARTS)
        if self.only and not self.profile:
            raise scenario_error("hardware.only", "selects parts of a profile; set hardware.profile")
        scenario_number("hardware.scale", self.scale, positive=True)
        if self.scale > 100:
            raise scenario_error("hardware.scale", f"{self.scale:g} is beyond 100")
        if self.scale != 1.0 and not self.profile:
            raise scenario_error("hardware.scale", "scales a profile; set hardware.profile")
        for part in PARTS:
            getattr(self, part).validate()
        if self.profile:
            explicit = [part for part in PARTS if getattr(self, part) != type(getattr(self, part))()]
            if explicit:
                raise scenario_error(f"hardware.{explicit[0]}", f"explicit fields do not mix with "
                                     f"profile {self.profile!r} (use one or the other)")  # fmt: skip

    def is_ideal(self) -> bool:
        """True when nothing differs from the ideal arm (then the diagram has no hardware systems)."""
        return not self.profile and all(getattr(self, f.name) == type(getattr(self, f.name))() for f in fields(self)
                                        if f.name in PARTS)  # fmt: skip


def check_joint_lists(config: HardwareConfig, n: int) -> None:
    """The per-joint lists have one value per joint of the model (checked when the arm is known)."""
    for part, name in (
        ("friction", "coulomb_Nm"),
        ("friction", "stribeck_Nm"),
        ("friction", "viscous_Nm_s_per_rad"),
        ("actuators", "torque_resolution_Nm"),
        ("encoders", "counts_per_revolution"),
    ):
        values = getattr(getattr(config, part), name)
        if values and len(values) != n:
            raise scenario_error(f"hardware.{part}.{name}", f"expected {n} values (one per joint), "
                                 f"got {len(values)}")  # fmt: skip
