"""Pushes on the last link: trapezoidal force profiles as `ExternallyAppliedSpatialForce`.

A push is a force of fixed direction in the world frame W, applied at a point fixed in the last
link (the body of the tool frame), with magnitude

    0 before start_s, rising linearly over rise_s to peak_N, held for hold_s, falling over fall_s.

Named directions (W: x forward from the base, y to the arm's left, z up), the push's sense:

* ``frontal``: from in front of the tool towards the base, (−1, 0, 0);
* ``below``: from under the tool, upwards, (0, 0, +1);
* ``left``: from the arm's left side (+y) towards its right, (0, −1, 0);
* ``vector``: any direction given as `vector` (normalised).
"""

import math
from dataclasses import dataclass, field

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.systems.framework import BasicVector, LeafSystem

from kernel_drake.config import scenario_choice, scenario_error, scenario_number, scenario_numbers

DIRECTIONS_W = {"frontal": (-1.0, 0.0, 0.0), "below": (0.0, 0.0, 1.0), "left": (0.0, -1.0, 0.0)}
PUSH_DIRECTIONS = (*DIRECTIONS_W, "vector")
MIN_DIRECTION_NORM = 1e-9  # a push's `vector` is normalised: shorter ones are numerically no direction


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

    def validate(self, name: str) -> None:
        """Check every field of the push `name` (e.g. `pushes[0]`); raises ScenarioError naming the field."""
        scenario_choice(f"{name}.direction", self.direction, PUSH_DIRECTIONS)
        if self.direction == "vector":
            scenario_numbers(f"{name}.vector", self.vector, length=3)
            if math.hypot(*self.vector) < MIN_DIRECTION_NORM:
                raise scenario_error(f"{name}.vector", f"a direction needs |vector| ≥ {MIN_DIRECTION_NORM:g}")
        elif self.vector:
            raise scenario_error(f"{name}.vector", f"only with direction: vector (got direction: {self.direction})")
        scenario_number(f"{name}.peak_N", self.peak_N, non_negative=True)
        for t in ("start_s", "rise_s", "hold_s", "fall_s"):
            scenario_number(f"{name}.{t}", getattr(self, t), non_negative=True)
        scenario_numbers(f"{name}.point_m", self.point_m, length=3)


def push_direction_W(push) -> np.ndarray:
    """Unit direction of a `PushConfig` in the world frame."""
    v = np.asarray(push.vector if push.direction == "vector" else DIRECTIONS_W[push.direction], float)
    return v / np.linalg.norm(v)


def push_magnitude_N(push, t: float) -> float:
    """Magnitude (N) of a push at time t (s): the trapezoid of the module docstring."""
    s = t - push.start_s
    if s <= 0.0:
        return 0.0
    if s < push.rise_s:
        return push.peak_N * s / push.rise_s
    s -= push.rise_s
    if s <= push.hold_s:
        return push.peak_N
    s -= push.hold_s
    if s < push.fall_s:
        return push.peak_N * (1.0 - s / push.fall_s)
    return 0.0


class PushSource(LeafSystem):
    """Outputs `spatial_forces` (list of ExternallyAppliedSpatialForce for the plant's
    applied-spatial-force port) and `force_W` (3, N: the total push force in W, for logs)."""

    def __init__(self, arm, pushes):
        super().__init__()
        self._body_index = arm.last_body.index()
        self._pushes = [(p, push_direction_W(p)) for p in pushes]
        self._points = [np.asarray(p.point_m, float) for p in pushes]
        self._zero = np.zeros(3)
        self._declare_spatial_forces()
        self.DeclareVectorOutputPort("force_W", 3, self._calc_force_W, prerequisites_of_calc={self.time_ticket()})

    def _declare_spatial_forces(self) -> None:
        """The `spatial_forces` output: computed from the time at every evaluation."""
        self.DeclareAbstractOutputPort(
            "spatial_forces",
            lambda: AbstractValue.Make([ExternallyAppliedSpatialForce()]),
            self._calc_spatial_forces,
            prerequisites_of_calc={self.time_ticket()},
        )

    def forces_W(self, t: float) -> list[np.ndarray]:
        """Each push's force vector in W (N) at time t."""
        return [push_magnitude_N(p, t) * u for p, u in self._pushes]

    def _calc_spatial_forces(self, context, output):
        # At every derivative evaluation: no Python call beyond one push_magnitude_N per push.
        t = context.get_time()
        forces = []
        for (push, u), point in zip(self._pushes, self._points):
            force = ExternallyAppliedSpatialForce()
            force.body_index = self._body_index
            force.p_BoBq_B = point
            force.F_Bq_W = SpatialForce(self._zero, push_magnitude_N(push, t) * u)
            forces += (force,)
        output.set_value(forces)

    def _calc_force_W(self, context, output: BasicVector):
        output.SetFromVector(sum(self.forces_W(context.get_time()), self._zero))
