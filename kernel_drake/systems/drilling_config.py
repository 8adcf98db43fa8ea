"""The `drilling` section of a scenario: the drill and the layers it cuts, checked without building
the resistance (`kernel_drake.systems.drilling`)."""

from dataclasses import dataclass, field

import numpy as np

from kernel_drake.config import scenario_choice, scenario_error, scenario_number, scenario_numbers

MAX_LAYERS = 20
# The accepted range of each number of the drilling section (SI units): a drill and a feed.
RANGES = {"diameter_m": (1e-4, 0.02), "spindle_rpm": (10.0, 1e5), "feed_m_per_s": (1e-5, 0.05),
          "feed_exponent": (0.2, 1.5), "contact_stiffness_N_per_m": (1e3, 1e7)}  # fmt: skip
# name -> (thrust coefficient k N/m, specific cutting energy u J/m³, lateral fraction ε)
MATERIALS = {"cortical": (16_000.0, 2.5e8, 0.05), "cancellous": (2_700.0, 5.0e7, 0.10)}
MATERIAL_CHOICES = (*MATERIALS, "explicit")


@dataclass
class LayerConfig:
    """One layer of the block, from the surface inwards."""

    thickness_m: float = 0.002
    material: str = "cortical"  # cortical, cancellous, or explicit (then the three below)
    thrust_coefficient_N_per_m: float = 0.0  # k of the law (explicit only)
    specific_energy_J_per_m3: float = 0.0  # u of the law (explicit only)
    lateral_fraction: float = 0.0  # ε, lateral force / thrust (explicit only)

    def validate(self, name: str) -> None:
        """Check every field of the layer `name` (e.g. `drilling.layers[0]`); raises ScenarioError naming the field."""
        scenario_number(f"{name}.thickness_m", self.thickness_m, positive=True)
        if self.thickness_m > 0.1:
            raise scenario_error(f"{name}.thickness_m", f"{self.thickness_m:g} m is beyond 0.1 m")
        scenario_choice(f"{name}.material", self.material, MATERIAL_CHOICES)
        explicit = ("thrust_coefficient_N_per_m", "specific_energy_J_per_m3", "lateral_fraction")
        for key in explicit:
            scenario_number(f"{name}.{key}", getattr(self, key), non_negative=True)
            if self.material != "explicit" and getattr(self, key):
                raise scenario_error(f"{name}.{key}", f"only with material: explicit (got {self.material})")
        if self.material == "explicit" and not self.thrust_coefficient_N_per_m:
            raise scenario_error(f"{name}.thrust_coefficient_N_per_m", "material: explicit needs k > 0")
        if self.lateral_fraction > 1.0:
            raise scenario_error(f"{name}.lateral_fraction", "must be at most 1")

    def constants(self) -> tuple[float, float, float]:
        """(k N/m, u J/m³, ε) of the layer's material."""
        if self.material == "explicit":
            return self.thrust_coefficient_N_per_m, self.specific_energy_J_per_m3, self.lateral_fraction
        return MATERIALS[self.material]


@dataclass
class DrillingConfig:
    """A drill fed along the tool axis into a layered block (off without layers)."""

    layers: list[LayerConfig] = field(default_factory=list)
    diameter_m: float = 0.0025
    point_angle_deg: float = 118.0
    spindle_rpm: float = 1000.0
    feed_m_per_s: float = 0.001
    feed_exponent: float = 0.6  # a of the thrust law
    standoff_m: float = 0.001  # the block's surface this far ahead of the start tool point
    overtravel_m: float = 0.001  # the feed stops this far beyond the last layer
    feed_start_s: float = 0.2  # the feed starts (the kernel self-motion runs from 0)
    contact_stiffness_N_per_m: float = 1.0e6  # k_c, drill tip on the hole's bottom (a 2.5 mm steel bit: ~2e7)
    lateral_direction: list[float] = field(default_factory=lambda: [0.0, 1.0, 0.0])  # world

    @property
    def enabled(self) -> bool:
        return bool(self.layers)

    @property
    def travel_m(self) -> float:
        """The commanded feed travel: standoff, the stack, the overtravel (m)."""
        return self.standoff_m + self.stack_m + self.overtravel_m

    @property
    def stack_m(self) -> float:
        return float(sum(layer.thickness_m for layer in self.layers))

    def validate(self) -> None:
        """Check every field of the `drilling` section (when enabled), its layers too; raises ScenarioError naming
        the field."""
        if not self.enabled:
            return
        if len(self.layers) > MAX_LAYERS:
            raise scenario_error("drilling.layers", f"{len(self.layers)} layers, more than {MAX_LAYERS}")
        for i, layer in enumerate(self.layers):
            layer.validate(f"drilling.layers[{i}]")
        for name, (low, high) in RANGES.items():
            scenario_number(f"drilling.{name}", getattr(self, name), positive=True)
            if not low <= getattr(self, name) <= high:
                raise scenario_error(f"drilling.{name}", f"must be {low:g} to {high:g}, got {getattr(self, name):g}")
        scenario_number("drilling.point_angle_deg", self.point_angle_deg, positive=True)
        if not 60.0 <= self.point_angle_deg <= 180.0:
            raise scenario_error("drilling.point_angle_deg", "must be 60 to 180 degrees")
        for name in ("standoff_m", "overtravel_m", "feed_start_s"):
            scenario_number(f"drilling.{name}", getattr(self, name), non_negative=True)
        if self.standoff_m > 0.05 or self.overtravel_m > 0.05:
            raise scenario_error("drilling.standoff_m", "standoff and overtravel must be at most 0.05 m")
        scenario_numbers("drilling.lateral_direction", self.lateral_direction, length=3)

    def point_height_m(self) -> float:
        """h_p: axial height of the drill's conical point."""
        return 0.5 * self.diameter_m / np.tan(np.radians(0.5 * self.point_angle_deg))

    def commanded_depth_m(self, t_s: float) -> float:
        """The commanded advance of the tool point along the hole axis at t_s (m, from the start)."""
        return self.feed_m_per_s * float(np.clip(t_s - self.feed_start_s, 0.0, self.travel_m / self.feed_m_per_s))


def validate_drilling(scenario) -> None:
    """The drilling section, and what it needs of the kernel section (the feed re-anchors)."""
    d, k = scenario.drilling, scenario.kernel
    d.validate()
    if not d.enabled:
        return
    if k.method == "kernel" and k.period_s == 0:
        raise scenario_error("kernel.period_s", "a drill's feed re-anchors: kernel.period_s must be positive")
    for name in ("manifold_iterations", "pose_feedback_gain_per_s"):
        if getattr(k, name):
            raise scenario_error(f"kernel.{name}", "not supported with drilling (the reference moves)")
