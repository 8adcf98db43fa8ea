"""LivePushSource: a push on the last link set by hand, from three Meshcat sliders.

The sliders (Drake's `Meshcat.AddSlider`, in the page's control panel) give the push's

* ``azimuth (deg)``: about the world's z, 0 = frontal (the force along −x, towards the base),
  90 = from the arm's left (along −y), as `kernel_drake.systems.pushes` names them;
* ``elevation (deg)``: above the horizontal plane, 90 = from below (along +z);
* ``push (N)``: its magnitude, 0 to the source's maximum (the arrow keys up and down step it).

The unit direction is u = (−cos e·cos a, −cos e·sin a, sin e). The source samples the sliders into
its discrete state every `period_s` (a periodic discrete update: the outputs are functions of the
context, as a trajectory source's are) and applies the force as an `ExternallyAppliedSpatialForce`
at a point fixed in the last link, as `PushSource` does; its ports are `PushSource`'s
(`spatial_forces`, `force_W`), so the builder wires it the same way (`Parts.push_source`).
"""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.systems.framework import BasicVector, LeafSystem

# Short labels: Meshcat's control panel shows about 16 characters of a label.
AZIMUTH, ELEVATION, MAGNITUDE = "azimuth (deg)", "elevation (deg)", "push (N)"
SLIDERS = (AZIMUTH, ELEVATION, MAGNITUDE)
SAMPLE_PERIOD_S = 0.02  # the sliders' sampling: 50 Hz, faster than a hand moves them
ANGLE_STEP_DEG = 5.0
MAGNITUDE_STEP_N = 0.5


def push_unit_W(azimuth_deg: float, elevation_deg: float) -> np.ndarray:
    """The push's unit direction in W from its azimuth and elevation (deg): the module docstring's u."""
    a, e = np.radians(azimuth_deg), np.radians(elevation_deg)
    return np.array([-np.cos(e) * np.cos(a), -np.cos(e) * np.sin(a), np.sin(e)])


def add_push_sliders(meshcat, *, max_N: float) -> None:
    """The three sliders of the module docstring, at a zero push (frontal); those already there are kept."""
    present = set(meshcat.GetSliderNames())
    specs = {
        AZIMUTH: (-180.0, 180.0, ANGLE_STEP_DEG, 0.0, "", ""),
        ELEVATION: (-90.0, 90.0, ANGLE_STEP_DEG, 0.0, "", ""),
        MAGNITUDE: (0.0, max_N, MAGNITUDE_STEP_N, 0.0, "ArrowDown", "ArrowUp"),
    }
    for name, (low, high, step, value, down, up) in specs.items():
        if name not in present:
            meshcat.AddSlider(name, low, high, step, value, decrement_keycode=down, increment_keycode=up)


class LivePushSource(LeafSystem):
    """Outputs `spatial_forces` (the push for the plant's applied-spatial-force port) and `force_W`
    (3, N, W) from its state [azimuth deg, elevation deg, magnitude N], which samples the Meshcat
    sliders every `period_s`; the push acts at `point_m` (m) in the last link's frame."""

    def __init__(self, arm, meshcat, point_m, *, max_N: float, period_s: float = SAMPLE_PERIOD_S):
        super().__init__()
        self._meshcat, self._max_N = meshcat, float(max_N)
        self._body_index = arm.last_body.index()
        self._point = np.asarray(point_m, float)
        add_push_sliders(meshcat, max_N=max_N)
        self._command = self.DeclareDiscreteState(self._read_sliders())
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=period_s, offset_sec=0.0, update=self._sample)
        self.DeclareStateOutputPort("command", self._command)
        self.DeclareAbstractOutputPort(
            "spatial_forces",
            lambda: AbstractValue.Make([ExternallyAppliedSpatialForce()]),
            self._calc_spatial_forces,
            prerequisites_of_calc={self.xd_ticket()},
        )
        self.DeclareVectorOutputPort("force_W", 3, self._calc_force_W, prerequisites_of_calc={self.xd_ticket()})

    def _read_sliders(self) -> np.ndarray:
        """[azimuth, elevation, magnitude] as the page's sliders are now (the magnitude within [0, max])."""
        values = np.array([self._meshcat.GetSliderValue(name) for name in SLIDERS])
        values[2] = np.clip(values[2], 0.0, self._max_N)
        return values

    def _sample(self, context, discrete_state) -> None:
        discrete_state.set_value(self._command, self._read_sliders())

    def force_W(self, context) -> np.ndarray:
        """The push's force (N, W) in this source's `context`."""
        azimuth, elevation, magnitude = context.get_discrete_state(self._command).get_value()
        return magnitude * push_unit_W(azimuth, elevation)

    def _calc_spatial_forces(self, context, output) -> None:
        force = ExternallyAppliedSpatialForce()
        force.body_index = self._body_index
        force.p_BoBq_B = self._point
        force.F_Bq_W = SpatialForce(np.zeros(3), self.force_W(context))
        output.set_value([force])

    def _calc_force_W(self, context, output: BasicVector) -> None:
        output.SetFromVector(self.force_W(context))
