"""OrientationErrorMonitor: the tool pose error against its pose at the start.

For a configuration q (from the plant state: "measured"; from q_d through the model's forward
kinematics: "theoretical", as in the paper's figures), with X_WT(q) the tool pose and X_ref the
reference pose:

* `euler_parameters` (4: e0 = cos(θ/2), then e·sin(θ/2)): the unit quaternion of
  R_refᵀ·R_WT (the rotation from the reference to the current tool frame, in the reference
  frame), with e0 ≥ 0;
* `orientation_error` (1, rad): θ = 2·atan2(|e|·sin(θ/2), e0), the angle of that rotation;
* `position_error` (3, m, world): p_WT − p_W,ref;
* `pose_error` (8): the three above in one vector [θ, e0, e1, e2, e3, Δx, Δy, Δz], for logging
  (one Python call per sample instead of three).
"""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem, ValueProducer


def pose_error(X_ref, X):
    """(angle rad, Euler parameters (4), position error (3) in W) of pose X against X_ref."""
    quaternion = X_ref.rotation().inverse().multiply(X.rotation()).ToQuaternion()
    e = np.array([quaternion.w(), quaternion.x(), quaternion.y(), quaternion.z()])
    if e[0] < 0:
        e = -e
    angle = 2.0 * np.arctan2(np.linalg.norm(e[1:]), e[0])
    return angle, e, X.translation() - X_ref.translation()


class OrientationErrorMonitor(LeafSystem):
    """Input `x` (2n: q rad, then velocities, which are ignored); outputs `orientation_error`
    (1, rad), `euler_parameters` (4), `position_error` (3, m, W), `pose_error` (8: all three)."""

    def __init__(self, arm, X_ref):
        super().__init__()
        self._arm = arm
        self._context = arm.plant.CreateDefaultContext()  # scratch for forward kinematics
        self._X_ref = X_ref
        self._x_port = self.DeclareVectorInputPort("x", 2 * arm.n)
        on_input = {self._x_port.ticket()}
        self._cache = self.DeclareCacheEntry(
            "pose_error",
            ValueProducer(allocate=lambda: AbstractValue.Make((0.0, np.zeros(4), np.zeros(3))), calc=self._calc_error),
            prerequisites_of_calc=on_input)
        on_cache = {self._cache.ticket()}
        self.DeclareVectorOutputPort("orientation_error", 1, self._out(lambda e: [e[0]]), prerequisites_of_calc=on_cache)
        self.DeclareVectorOutputPort("euler_parameters", 4, self._out(lambda e: e[1]), prerequisites_of_calc=on_cache)
        self.DeclareVectorOutputPort("position_error", 3, self._out(lambda e: e[2]), prerequisites_of_calc=on_cache)
        self.DeclareVectorOutputPort("pose_error", 8, self._out(lambda e: np.concatenate([[e[0]], e[1], e[2]])),
                                     prerequisites_of_calc=on_cache)

    def _calc_error(self, context, value):
        q = self._x_port.Eval(context)[: self._arm.n]
        self._arm.plant.SetPositions(self._context, q)
        X = self._arm.tool_frame.CalcPoseInWorld(self._context)
        value.set_value(pose_error(self._X_ref, X))

    def _out(self, pick):
        def calc(context, output: BasicVector):
            output.SetFromVector(pick(self._cache.Eval(context)))
        return calc
