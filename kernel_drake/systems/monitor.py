"""OrientationErrorMonitor: the tool pose error against its pose at the start.

For a configuration q (from the plant state: "measured"; from q_d through the model's forward
kinematics: "theoretical", as in the paper's figures), with X_WT(q) the tool pose and X_ref the
reference pose, the error of `kernel_drake.kinematics.pose.pose_error`:

* `euler_parameters` (4: e0 = cos(θ/2), then e·sin(θ/2)): the unit quaternion of
  R_refᵀ·R_WT (the rotation from the reference to the current tool frame, in the reference
  frame), with e0 ≥ 0;
* `orientation_error` (1, rad): θ, the angle of that rotation;
* `position_error` (3, m, world): p_WT − p_W,ref;
* `pose_error` (8): the three above in one vector [θ, e0, e1, e2, e3, Δx, Δy, Δz].

A run does not log these outputs: `pose_errors(t_s, q_rows)` computes the same values, bit for
bit (the same function), from the logged plant state or x_desired after the simulation, so the
monitors cost nothing while it runs unless something reads them then (the watchdog's tolerances).

With `reference_at` (a function of the time, s → X_ref(t)) the reference moves, e.g. with a
drill's commanded feed (`kernel_drake.systems.feed_source.FeedProfile.reference`); default: X_ref, fixed.
"""

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from kernel_drake.kinematics.pose import orientation_error


class OrientationErrorMonitor(LeafSystem):
    """Input `x` (2n: q rad, then velocities, which are ignored); outputs `orientation_error`
    (1, rad), `euler_parameters` (4), `position_error` (3, m, W), `pose_error` (8: all three)."""

    def __init__(self, arm, X_ref, *, reference_at=None):
        super().__init__()
        self._arm = arm
        self._context = arm.plant.CreateDefaultContext()  # scratch for forward kinematics
        self._X_ref = X_ref
        self._R_ref_inverse, self._p_ref = X_ref.rotation().inverse(), X_ref.translation()
        self._reference_at = reference_at
        self._x_port = self.DeclareVectorInputPort("x", 2 * arm.n)
        on = {self._x_port.ticket()} | ({self.time_ticket()} if reference_at else set())
        # `pose_error` computes; the others are slices of it (output ports are cached).
        self._pose_port = self.DeclareVectorOutputPort("pose_error", 8, self._calc_pose_error, prerequisites_of_calc=on)
        on_pose = {self._pose_port.cache_entry().ticket()}
        for name, part in (
            ("orientation_error", slice(0, 1)),
            ("euler_parameters", slice(1, 5)),
            ("position_error", slice(5, 8)),
        ):
            self.DeclareVectorOutputPort(name, part.stop - part.start, self._slice(part), prerequisites_of_calc=on_pose)

    def _write_pose_error(self, t_s: float, q, value) -> None:
        """value[:] = [θ, e, p_WT − p_ref] at time t_s (s) and configuration q (rad): `pose_error`'s
        values (for the fixed reference, its rotation's inverse and its position taken once)."""
        self._arm.plant.SetPositions(self._context, *self._arm.instance_args, q)
        X = self._arm.tool_frame.CalcPoseInWorld(self._context)
        if self._reference_at:
            X_ref = self._reference_at(t_s)
            R_ref_inverse, p_ref = X_ref.rotation().inverse(), X_ref.translation()
        else:
            R_ref_inverse, p_ref = self._R_ref_inverse, self._p_ref
        value[0], value[1:5], _ = orientation_error(R_ref_inverse, X)
        value[5:] = X.translation() - p_ref

    def _calc_pose_error(self, context, output: BasicVector):
        q = self._x_port.Eval(context)[: self._arm.n]
        self._write_pose_error(context.get_time(), q, output.get_mutable_value())

    def pose_errors(self, t_s, q_rows) -> np.ndarray:
        """`pose_error` (one row of 8 each) at the times t_s (s) and configurations q_rows (rows of n, rad)."""
        errors = np.empty((len(q_rows), 8))
        for t, q, row in zip(t_s, q_rows, errors):
            self._write_pose_error(t, q, row)
        return errors

    def _slice(self, part):
        def calc(context, output: BasicVector):
            output.SetFromVector(self._pose_port.Eval(context)[part])

        return calc
