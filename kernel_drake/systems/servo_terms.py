"""The servo's Python parts (`kernel_drake.systems.servo`): what Drake has no system for.

* `ServoModelTerms`: the terms of eq. (8) that need the servo model's kinematics — the force
  feedforward −J_Fᵀ F (J_F in the sensor frame) and, with `null_space_stiffness_ratio` < 1, the
  PD softened along SF_0; evaluated once per servo sample;
* `SaturationFlags`: which joints' torques are beyond their effort limits; evaluated only when read.

Both are scalar-convertible to AutoDiffXd (for `Linearize` of a continuous-time servo).
"""

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from kernel_drake.kinematics.sensibility import kernel_svd


@TemplateSystem.define("ServoModelTerms_", T_list=[float, AutoDiffXd])
def ServoModelTerms_(T):
    class Impl(LeafSystem_[T]):
        """The servo's terms that need its model's kinematics, for which Drake has no system:
        input `x_measured` (2n); with feedforward `wrench_sensor` (6: torque N·m, force N, in S);
        with null-space compliance `w` (2n: [z − Δq, ż − Δq̇]); output `tau_model` (n, N·m) =
        K_s (z − Δq) + C_s (ż − Δq̇) (with compliance) − J_Fᵀ F. Scalar-convertible to AutoDiffXd."""

        def _construct(self, arm, gains, *, force_feedforward: str, null_space_stiffness_ratio: float,
                       kernel_basis=None, converter=None):  # fmt: skip
            LeafSystem_[T].__init__(self, converter)
            self._args = (arm, gains, dict(force_feedforward=force_feedforward, kernel_basis=kernel_basis,
                                           null_space_stiffness_ratio=null_space_stiffness_ratio))  # fmt: skip
            n = self._n = arm.n
            plant = self._plant = arm.plant if T is float else arm.plant.ToAutoDiffXd()
            # Scratch for the kinematics; a copy of the model's context (its parameters may be perturbed,
            # `kernel_drake.systems.hardware.model_error`; AutoDiffXd: the defaults).
            self._context = arm.context.Clone() if T is float else plant.CreateDefaultContext()
            self._take_frames(arm, plant, force_feedforward)
            self._feedforward = force_feedforward != "none" and arm.sensor_joint is not None
            self._feedforward_at_sensor = force_feedforward != "last_link"
            self._ns_ratio = null_space_stiffness_ratio
            self._Ik1, self._Ik2 = gains.inertia * gains.K1, gains.inertia * gains.K2
            self._kernel_basis = kernel_basis if kernel_basis is not None else kernel_svd
            self._x_port = self.DeclareVectorInputPort("x_measured", 2 * n)
            self._wrench_port = self.DeclareVectorInputPort("wrench_sensor", 6) if self._feedforward else None
            self._w_port = self.DeclareVectorInputPort("w", 2 * n) if null_space_stiffness_ratio < 1 else None
            self.DeclareVectorOutputPort("tau_model", n, self._calc_tau_model)

        def _construct_copy(self, other, converter=None):
            arm, gains, kwargs = other._args
            Impl._construct(self, arm, gains, converter=converter, **kwargs)

        def _take_frames(self, arm, plant, force_feedforward: str):
            """The sensor, feedforward, tool and world frames of `plant` (this system's scalar type)."""
            self._sensor_frame = plant.get_frame(arm.sensor_frame.index()) if arm.sensor_frame else None
            # J_F is the Jacobian of a frame fixed to this body, at the sensor origin.
            ff_frame = arm.last_body.body_frame() if force_feedforward == "last_link" else arm.sensor_frame
            self._feedforward_frame = plant.get_frame(ff_frame.index()) if ff_frame else None
            self._tool_frame = plant.get_frame(arm.tool_frame.index())
            self._world_frame, self._origin = plant.world_frame(), np.zeros(3)

        def _calc_tau_model(self, context, output):
            # At every servo sample: the model's kinematics once, for both terms.
            self._plant.SetPositions(self._context, self._x_port.Eval(context)[: self._n])
            if self._w_port is None:
                output.SetFromVector(-(self._wrench_port.Eval(context) @ self._force_jacobian_in_S()))
                return
            tau = self._null_space_compliant_pd(self._w_port.Eval(context))
            if self._feedforward:
                tau -= self._wrench_port.Eval(context) @ self._force_jacobian_in_S()
            output.SetFromVector(tau)

        def _null_space_compliant_pd(self, w):
            """K_s (z − Δq) + C_s (ż − Δq̇) with the stiffness and damping softened along SF_0."""
            n = self._n
            W = self._world_frame
            J = self._plant.CalcJacobianSpatialVelocity(
                self._context, JacobianWrtVariable.kV, self._tool_frame, self._origin, W, W
            )
            D = self._kernel_basis(J)
            tau = 0
            for S, r, e in ((self._Ik1, self._ns_ratio, w[:n]), (self._Ik2, np.sqrt(self._ns_ratio), w[n:])):
                SD = S[:, None] * D
                tau = tau + S * e - (1.0 - r) * SD @ np.linalg.solve(D.T @ SD, SD.T @ e)
            return tau

        def _force_jacobian_in_S(self):
            """J_F: 6×n spatial Jacobian of the feedforward frame's point at the sensor origin,
            expressed in the sensor frame S (so that N = −J_Fᵀ F_S takes the reading as it is)."""
            S = self._sensor_frame
            if self._feedforward_at_sensor:
                frame, p = S, self._origin
            else:
                frame = self._feedforward_frame
                p = S.CalcPose(self._context, frame).translation()
            return self._plant.CalcJacobianSpatialVelocity(
                self._context, JacobianWrtVariable.kV, frame, p, self._world_frame, S
            )

    return Impl


ServoModelTerms = ServoModelTerms_[None]


@TemplateSystem.define("SaturationFlags_", T_list=[float, AutoDiffXd])
def SaturationFlags_(T):
    class Impl(LeafSystem_[T]):
        """Input `tau` (n, N·m, before saturation); output `saturated` (n): 1 where |τ_j| exceeds
        the effort limit (N·m), else 0. Computed only when read (the loggers, the watchdog)."""

        def _construct(self, effort_Nm, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._effort = np.asarray(effort_Nm, float)
            self._tau_port = self.DeclareVectorInputPort("tau", self._effort.size)
            self.DeclareVectorOutputPort("saturated", self._effort.size, self._calc_saturated)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._effort, converter=converter)

        def _calc_saturated(self, context, output):
            output.SetFromVector((np.abs(self._tau_port.Eval(context)) > self._effort).astype(float))

    return Impl


SaturationFlags = SaturationFlags_[None]
