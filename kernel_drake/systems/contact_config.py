"""The `contact` section of a scenario: the bodies, their layers and materials, the tool tip, checked
without building the contact world (`kernel_drake.systems.contact`)."""

import math
from dataclasses import dataclass, field

import numpy as np

from kernel_drake.config import scenario_error, scenario_number, scenario_numbers
from kernel_drake.imports import lazy

geometry = lazy("pydrake.geometry")  # what only building the world needs: the shapes and their properties
drake_math = lazy("pydrake.math")
drake_plant = lazy("pydrake.multibody.plant")


MAX_BODIES = 20
MAX_LAYERS = 20
MAX_SIZE_M = 10.0  # a box's side; beyond it a body is no plate, block or wall of an arm's cell
MIN_SIZE_M = 1e-4


@dataclass
class ContactMaterial:
    """One side's contact properties (Drake's ProximityProperties of its geometry)."""

    point_stiffness_N_per_m: float = 1e5
    hunt_crossley_dissipation_s_per_m: float = 1.0
    relaxation_time_s: float = 0.01  # SAP's dissipation (linear Kelvin–Voigt), in place of Hunt–Crossley's
    static_friction: float = 0.5
    dynamic_friction: float = 0.5
    hydroelastic_modulus_Pa: float = 0.0  # 0: no compliant hydroelastic geometry (point contact only)
    resolution_hint_m: float = 0.005  # the hydroelastic mesh's refinement (with a modulus)

    def validate(self, where: str) -> None:
        """Check the material's fields; `where` names it in errors."""
        scenario_number(f"{where}.point_stiffness_N_per_m", self.point_stiffness_N_per_m, positive=True)
        scenario_number(f"{where}.hunt_crossley_dissipation_s_per_m", self.hunt_crossley_dissipation_s_per_m,
                        non_negative=True)  # fmt: skip
        scenario_number(f"{where}.relaxation_time_s", self.relaxation_time_s, non_negative=True)
        scenario_number(f"{where}.static_friction", self.static_friction, non_negative=True)
        scenario_number(f"{where}.dynamic_friction", self.dynamic_friction, non_negative=True)
        if self.dynamic_friction > self.static_friction:
            raise scenario_error(f"{where}.dynamic_friction", "must not exceed static_friction (Coulomb friction)")
        scenario_number(f"{where}.hydroelastic_modulus_Pa", self.hydroelastic_modulus_Pa, non_negative=True)
        scenario_number(f"{where}.resolution_hint_m", self.resolution_hint_m, positive=True)

    def properties(self) -> "geometry.ProximityProperties":
        """The ProximityProperties of a geometry of this material."""
        props = geometry.ProximityProperties()
        friction = drake_plant.CoulombFriction(self.static_friction, self.dynamic_friction)
        geometry.AddContactMaterial(dissipation=self.hunt_crossley_dissipation_s_per_m,
                           point_stiffness=self.point_stiffness_N_per_m, friction=friction,
                           properties=props)  # fmt: skip
        props.AddProperty("material", "relaxation_time", self.relaxation_time_s)
        if self.hydroelastic_modulus_Pa > 0:
            geometry.AddCompliantHydroelasticProperties(self.resolution_hint_m, self.hydroelastic_modulus_Pa, props)
        return props


@dataclass
class ContactLayer:
    """One layer of a layered body: its thickness along the body's z axis and its material."""

    thickness_m: float = 0.001
    material: ContactMaterial = field(default_factory=ContactMaterial)


@dataclass
class ContactBody:
    """A box welded to the world (or, with `breakaway_force_N`, on a prismatic joint): `size_m` its sides,
    its centre and orientation in W; with `layers`, a stack of boxes filling it from its +z face down
    (layer 0 the face the tool meets), each with its own material (the thicknesses sum to the box's z
    side; the body's `material` is then unused)."""

    name: str = "plate"
    size_m: list[float] = field(default_factory=lambda: [0.2, 0.2, 0.01])
    xyz_m: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    rpy_deg: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    material: ContactMaterial = field(default_factory=ContactMaterial)
    layers: list[ContactLayer] = field(default_factory=list)
    breakaway_force_N: float = 0.0  # > 0: the body gives way once the tool presses it harder (`Breakaway`)
    # a breakable body is a free body on a prismatic joint along its −z axis (into it, the way the tool
    # presses), held until it gives way, then free over this travel (the joint's range), with this damping
    breakaway_travel_m: float = 0.01
    breakaway_damping_N_s_per_m: float = 20.0
    breakaway_mass_kg: float = 0.1

    @property
    def breakable(self) -> bool:
        """The body gives way (on its prismatic joint) once pressed harder than `breakaway_force_N`."""
        return self.breakaway_force_N > 0

    def validate(self, where: str) -> None:
        """Check the body's fields; `where` names it in errors."""
        if not self.name or not self.name.replace("_", "").isalnum():
            raise scenario_error(f"{where}.name", f"expected a name of letters, digits and _, got {self.name!r}")
        scenario_numbers(f"{where}.size_m", self.size_m, length=3)
        if not all(MIN_SIZE_M <= s <= MAX_SIZE_M for s in self.size_m):
            raise scenario_error(
                f"{where}.size_m", f"each side in [{MIN_SIZE_M:g}, {MAX_SIZE_M:g}] m, got {self.size_m}"
            )
        scenario_numbers(f"{where}.xyz_m", self.xyz_m, length=3)
        scenario_numbers(f"{where}.rpy_deg", self.rpy_deg, length=3)
        self.material.validate(f"{where}.material")
        self._validate_layers(where)
        scenario_number(f"{where}.breakaway_force_N", self.breakaway_force_N, non_negative=True)
        scenario_number(f"{where}.breakaway_travel_m", self.breakaway_travel_m, positive=True)
        if self.breakaway_travel_m > MAX_SIZE_M:
            raise scenario_error(f"{where}.breakaway_travel_m", f"more than {MAX_SIZE_M:g} m")
        scenario_number(f"{where}.breakaway_damping_N_s_per_m", self.breakaway_damping_N_s_per_m, non_negative=True)
        scenario_number(f"{where}.breakaway_mass_kg", self.breakaway_mass_kg, positive=True)

    def _validate_layers(self, where: str) -> None:
        """Each layer's thickness and material; together they fill the box's z side."""
        if len(self.layers) > MAX_LAYERS:
            raise scenario_error(f"{where}.layers", f"{len(self.layers)} layers, more than {MAX_LAYERS}")
        for i, layer in enumerate(self.layers):
            scenario_number(f"{where}.layers[{i}].thickness_m", layer.thickness_m, positive=True)
            if layer.thickness_m < MIN_SIZE_M:
                raise scenario_error(f"{where}.layers[{i}].thickness_m", f"thinner than {MIN_SIZE_M:g} m")
            layer.material.validate(f"{where}.layers[{i}].material")
        total = sum(layer.thickness_m for layer in self.layers)
        if self.layers and not math.isclose(total, self.size_m[2], rel_tol=1e-6):
            raise scenario_error(f"{where}.layers", f"the thicknesses sum to {total:g} m, the box's z side is "
                                 f"{self.size_m[2]:g} m")  # fmt: skip

    def pieces(self) -> list:
        """[(geometry name, X_WG, box, material)]: the box itself, or one box per layer from the +z face."""
        if not self.layers:
            return [(self.name, self.X_WB, geometry.Box(*self.size_m), self.material)]
        pieces, top = [], 0.5 * self.size_m[2]
        for i, layer in enumerate(self.layers):
            X_BL = drake_math.RigidTransform([0.0, 0.0, top - 0.5 * layer.thickness_m])
            box = geometry.Box(self.size_m[0], self.size_m[1], layer.thickness_m)
            pieces.append((f"{self.name}_layer{i}", self.X_WB.multiply(X_BL), box, layer.material))
            top -= layer.thickness_m
        return pieces

    @property
    def X_WB(self) -> "drake_math.RigidTransform":
        """The box's pose in W."""
        return drake_math.RigidTransform(
            drake_math.RollPitchYaw(np.radians(self.rpy_deg)), np.asarray(self.xyz_m, float)
        )

    def signed_distance_m(self, p_W) -> float:
        """The signed distance (m) of the point p_W from the box's surface (< 0 inside)."""
        p_B = self.X_WB.inverse().multiply(np.asarray(p_W, float))
        q = np.abs(p_B) - 0.5 * np.asarray(self.size_m, float)
        return float(np.linalg.norm(np.maximum(q, 0.0)) + min(q.max(), 0.0))


@dataclass
class ToolTip:
    """The tool's tip sphere: its radius and its centre in the tool frame T."""

    radius_m: float = 0.005
    offset_m: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    material: ContactMaterial = field(default_factory=lambda: ContactMaterial(point_stiffness_N_per_m=1e8))

    def validate(self) -> None:
        """Check the tip's fields."""
        scenario_number("contact.tool_tip.radius_m", self.radius_m, positive=True)
        if not 1e-4 <= self.radius_m <= 0.1:
            raise scenario_error("contact.tool_tip.radius_m", f"expected 0.1 mm to 100 mm, got {self.radius_m:g} m")
        scenario_numbers("contact.tool_tip.offset_m", self.offset_m, length=3)
        if np.linalg.norm(self.offset_m) > 0.5:
            raise scenario_error("contact.tool_tip.offset_m", "more than 0.5 m from the tool frame")
        self.material.validate("contact.tool_tip.material")


@dataclass
class ContactConfig:
    """The contact world (module docstring): off without bodies."""

    bodies: list[ContactBody] = field(default_factory=list)
    tool_tip: ToolTip = field(default_factory=ToolTip)

    @property
    def enabled(self) -> bool:
        return bool(self.bodies)

    def validate(self) -> None:
        """Check every field of the `contact` section; raises ScenarioError naming the field."""
        if len(self.bodies) > MAX_BODIES:
            raise scenario_error("contact.bodies", f"{len(self.bodies)} bodies, more than {MAX_BODIES}")
        names = set()
        for i, body in enumerate(self.bodies):
            body.validate(f"contact.bodies[{i}]")
            if body.name in names:
                raise scenario_error(f"contact.bodies[{i}].name", f"{body.name!r} is used by another body")
            names.add(body.name)
        self.tool_tip.validate()
