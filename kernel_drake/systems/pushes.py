"""Pushes on the last link: trapezoidal force profiles as `ExternallyAppliedSpatialForce`.

A push is a force of fixed direction in the world frame W, applied at a point fixed in the last
link (the body of the tool frame), with magnitude

    0 before start_s, rising linearly over rise_s to peak_N, held for hold_s, falling over fall_s.

Each push's profile (start_s, rise_s, peak_N, hold_s, fall_s) is a parameter of the
context (`PushSource.set_profile`), so runs of one built diagram may push with other profiles.

Named directions (W: x forward from the base, y to the arm's left, z up), the push's sense:

* ``frontal``: from in front of the tool towards the base, (−1, 0, 0);
* ``below``: from under the tool, upwards, (0, 0, +1);
* ``left``: from the arm's left side (+y) towards its right, (0, −1, 0);
* ``vector``: any direction given as `vector` (normalised).
"""

from typing import NamedTuple

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.systems.framework import BasicVector, LeafSystem

from kernel_drake.systems.push_config import DIRECTIONS_W as DIRECTIONS_W
from kernel_drake.systems.push_config import PushConfig as PushConfig
from kernel_drake.systems.push_config import push_direction_W, push_magnitude_N

PROFILE_FIELDS = ("start_s", "rise_s", "peak_N", "hold_s", "fall_s")  # a push's profile parameter, in order


class Profile(NamedTuple):
    """A push's trapezoid (s, s, N, s, s) as `push_magnitude_N` reads it."""

    start_s: float
    rise_s: float
    peak_N: float
    hold_s: float
    fall_s: float

    @staticmethod
    def of(push) -> "Profile":
        """The profile of a `PushConfig`."""
        return Profile(*(float(getattr(push, name)) for name in PROFILE_FIELDS))


class PushSource(LeafSystem):
    """Outputs `spatial_forces` (list of ExternallyAppliedSpatialForce for the plant's
    applied-spatial-force port) and `force_W` (3, N: the total push force in W, for logs); one
    abstract parameter per push, its `Profile` (module docstring)."""

    def __init__(self, arm, pushes):
        super().__init__()
        self._body_index = arm.last_body.index()
        self._pushes = [(p, push_direction_W(p)) for p in pushes]
        self._points = [np.asarray(p.point_m, float) for p in pushes]
        # abstract parameters: one Python read per push and evaluation (a numeric one is a vector to unpack)
        self._profiles = [self.DeclareAbstractParameter(AbstractValue.Make(Profile.of(p))) for p in pushes]
        self._terms = [(i, u, point) for i, (_, u), point in zip(self._profiles, self._pushes, self._points)]
        self._zero = np.zeros(3)
        self._declare_spatial_forces()
        self.DeclareVectorOutputPort("force_W", 3, self._calc_force_W,
                                     prerequisites_of_calc={self.time_ticket(), self.all_parameters_ticket()})  # fmt: skip

    def set_profile(self, context, index: int, push) -> None:
        """Push `index` follows the profile of `push` (a `PushConfig`) in `context` (this system's)."""
        context.get_mutable_abstract_parameter(self._profiles[index]).set_value(Profile.of(push))

    def profile(self, context, index: int) -> Profile:
        """Push `index`'s profile in `context` (this system's)."""
        return context.get_abstract_parameter(self._profiles[index]).get_value()

    def _declare_spatial_forces(self) -> None:
        """The `spatial_forces` output: computed from the time at every evaluation."""
        self.DeclareAbstractOutputPort(
            "spatial_forces",
            lambda: AbstractValue.Make([ExternallyAppliedSpatialForce()]),
            self._calc_spatial_forces,
            prerequisites_of_calc={self.time_ticket(), self.all_parameters_ticket()},
        )

    def forces_W(self, context) -> list[np.ndarray]:
        """Each push's force vector in W (N) at the context's time, by its profile there."""
        t = context.get_time()
        return [push_magnitude_N(self.profile(context, i), t) * u for i, (_, u) in enumerate(self._pushes)]

    def _calc_spatial_forces(self, context, output):
        # At every derivative evaluation: per push one parameter read and one push_magnitude_N, no
        # other Python call (`forces_W`'s helpers would be three more per evaluation).
        t = context.get_time()
        forces = []
        for parameter, u, point in self._terms:
            profile = context.get_abstract_parameter(parameter).get_value()
            force = ExternallyAppliedSpatialForce()
            force.body_index = self._body_index
            force.p_BoBq_B = point
            force.F_Bq_W = SpatialForce(self._zero, push_magnitude_N(profile, t) * u)
            forces += (force,)
        output.set_value(forces)

    def _calc_force_W(self, context, output: BasicVector):
        output.SetFromVector(sum(self.forces_W(context), self._zero))
