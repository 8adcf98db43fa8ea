"""ForceSensorModel: the 6-axis force/torque sensor between the 6th and the 7th body.

The reading comes from the plant's physics — the reaction wrench of the `ft_sensor` weld
(`MultibodyPlant.get_reaction_forces_output_port`) — never from the push source. It is the
wrench that the world applies to the bodies beyond the sensor (the push), about the origin of
the sensor frame S and expressed in S, ordered (torque N·m, force N):

    F_ext_S = −F_C_S − G_S

with F_C_S the weld's reaction on its child (tool side) and G_S the weight of the bodies beyond
the sensor (subtracted when `tare` is on). In static equilibrium of those bodies this equals
the push exactly; their inertial forces (m·a, small at kernel speeds) remain in the reading,
as in a real sensor. The reading starts at zero (the arm starts at rest, unpushed, tared) and
is sampled every `period_s` from t = 0, then bias, seeded Gaussian noise (from a Drake
`RandomSource` wired to the `noise` input), a first-order low-pass and range saturation.

Faults (`fault`, active for `fault_window_s` = [start, end) s), and what the servo then feeds
forward:

* ``stuck``: the reading freezes at its last value before the window — a push that ends during
  the window keeps being "compensated", so the arm is pushed by its own feedforward;
* ``dropout``: the reading is zero — the feedforward vanishes and the servo alone holds the push;
* out of range (``range``): each component saturates at ±range — a larger push is under-
  compensated by the excess;
* ``bias`` and ``noise_std``: a constant offset (fed forward as a phantom push) and white noise
  (filtered by the low-pass).
"""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialAcceleration, SpatialForce
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import LeafSystem

from kernel_drake.systems.pushes import push_direction_W, push_magnitude_N
from kernel_drake.systems.sensor_config import SensorConfig
from kernel_drake.systems.sensor_tare import OutboardWeight, gravity_axis


class ForceSensorModel(LeafSystem):
    """Inputs `reaction_forces` (from the plant), `x_measured` (2n: the plant state, for the
    tare's weight in S) and, with noise, `noise` (6, unit Gaussian); output `wrench_sensor`
    (6: torque N·m, force N, in S); with `feedforward_model` also `tau_feedforward` (n, N·m),
    the servo's −J_Sᵀ F of the reading, written in the same sample (`_declare_feedforward`).
    `x_measured_is_plant_state`: x_measured is the plant's own state (ideal encoders), so that
    a sample may read the plant's context (`read_plant_context`)."""

    def __init__(
        self,
        arm,
        *,
        period_s: float,
        cutoff_hz: float = 0.0,
        tare: bool = True,
        bias=(),
        noise_std=(),
        range_=(),
        fault: str = "",
        fault_window_s=(),
        feedforward_model=None,
        x_measured_is_plant_state: bool = False,
    ):
        super().__init__()
        if arm.sensor_joint is None:
            raise ValueError(f"{arm.model_path}: the model has no 'ft_sensor' weld for the force sensor")
        plant = arm.plant
        self._plant = plant
        self._n, self._instance_args = arm.n, arm.instance_args
        self._context = plant.CreateDefaultContext()  # scratch for the tare's kinematics
        # The port lists the joints in JointIndex order without removed ones (Drake's joint ordinal).
        self._joint_index = list(plant.GetJointIndices()).index(arm.sensor_joint.index())
        self._frame_S = arm.sensor_frame
        # The bodies beyond the sensor, whose weight the tare removes; their composite centre of
        # mass in S moves with the joints beyond the weld: in closed form of the one joint beyond it
        # where that holds (`sensor_tare`), else Drake's composite spatial inertia at every sample.
        self._outboard = [body.index() for body in arm.bodies_outboard_of_sensor()]
        self._weight = OutboardWeight.of(arm, self._frame_S, self._outboard, arm.sensor_joint) if tare else None
        # g_S from the feedforward's Jacobian (its first joint's axis in S) where gravity is along that axis.
        axis = gravity_axis(arm) if self._weight is not None else None
        self._axis_column, self._axis_weight = (None, None) if axis is None else (axis[0], self._weight.scaled(axis[1]))
        self._g_W = plant.gravity_field().gravity_vector()
        self._zero_3 = np.zeros(3)
        self._tare = tare
        self._bias = np.asarray(bias, float) if len(bias) else np.zeros(6)
        self._has_bias = bool(np.any(self._bias))
        self._noise_std = np.asarray(noise_std, float) if len(noise_std) else None
        self._range = np.asarray(range_, float) if len(range_) else None
        self._fault = fault
        self._fault_window = tuple(fault_window_s) if fault else (np.inf, np.inf)
        self._alpha = 1.0 - np.exp(-2.0 * np.pi * cutoff_hz * period_s) if cutoff_hz > 0 else 1.0

        self._reaction_port = self.DeclareAbstractInputPort(
            "reaction_forces", AbstractValue.Make([SpatialForce()] * plant.num_joints())
        )
        self._x_port = self.DeclareVectorInputPort("x_measured", 2 * arm.n)
        self._noise_port = self.DeclareVectorInputPort("noise", 6) if self._noise_std is not None else None
        self._state = self.DeclareDiscreteState(6)
        self.DeclareStateOutputPort("wrench_sensor", self._state)
        self._feedforward = None if feedforward_model is None else self._declare_feedforward(feedforward_model)
        self._reads_plant = x_measured_is_plant_state and self._may_read_plant(arm)
        self._bound_context, self._plant_context, self._x_view = None, None, None
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=period_s, offset_sec=0.0, update=self._sample)

    def _declare_feedforward(self, model) -> tuple:
        """The servo's force feedforward, computed at each sample with the reading (one Python entry
        point per sample for both): state and output `tau_feedforward` (n, N·m) = −J_Sᵀ F, J_S the
        spatial Jacobian of the sensor frame S of the servo's `model` (an Arm: the plant, or its
        perturbed copy) at the sample's x_measured, expressed in S, and F the reading before the
        sample (the one the servo holds over the sample period); (state index, model's plant,
        its scratch context, S, world frame, its arm's `instance_args`)."""
        index = self.DeclareDiscreteState(model.n)
        self.DeclareStateOutputPort("tau_feedforward", index)
        S = model.plant.get_frame(model.sensor_frame.index())
        # The servo's model is this plant (ideal hardware): one scratch context, one kinematics pass
        # for the Jacobian and the tare.
        model_context = self._context if model.plant is self._plant else model.context.Clone()
        return index, model.plant, model_context, S, model.plant.world_frame(), model.instance_args

    def _may_read_plant(self, arm) -> bool:
        """Whether a sample may read the plant's context (`read_plant_context`), x_measured being the
        plant's state: a continuous plant of the arm alone that is the servo's model, the tare in
        closed form from the feedforward's Jacobian, and of the imperfections at most the low-pass."""
        plant = self._plant
        return (
            self._feedforward is not None and self._feedforward[2] is self._context and not self._instance_args
            and plant.time_step() == 0 and plant.num_multibody_states() == 2 * arm.n and self._axis_weight is not None
            and not (self._fault or self._has_bias or self._noise_std is not None or self._range is not None)
        )  # fmt: skip

    def read_plant_context(self, root_context) -> None:
        """Read the plant's own context of `root_context` (a simulator's) at each of its samples
        where the sensor allows it (x_measured the continuous plant's state, the servo's model the
        plant, the tare in closed form, no imperfection but the low-pass): the feedforward's
        Jacobian and the tare then use the plant's kinematics at x, which the reaction forces compute
        anyway, in place of the scratch context set from x_measured (`_sample_on_plant`: the same
        values, bit for bit). A sample in any other root context uses the scratch context. The
        sensor keeps the last root context it was given (and so its simulator) until it is given
        another; after `Simulator.reset_context`, give it the new one."""
        if not self._reads_plant:
            return
        plant_context = self._plant.GetMyContextFromRoot(root_context)
        self._x_view = plant_context.get_continuous_state_vector().get_value()  # the integrator writes in place
        self._plant_context = plant_context
        self._bound_context = self.GetMyContextFromRoot(root_context)

    def _write_feedforward(self, discrete_state, reading, x):
        """tau_feedforward = −J_Sᵀ F of the current `reading` at x_measured `x`; J_S if the tare's
        scratch context is now at x (the servo's model is this plant), else None."""
        index, plant, model_context, S, W, instance_args = self._feedforward
        if instance_args:  # a contact world's bodies share the plant: the arm's positions alone
            plant.SetPositions(model_context, *instance_args, x[: self._n])
        else:  # the arm alone: its whole state in one call (the velocities too: nothing here reads them)
            plant.SetPositionsAndVelocities(model_context, x)
        J = plant.CalcJacobianSpatialVelocity(model_context, JacobianWrtVariable.kV, S, self._zero_3, W, S)
        discrete_state.set_value(index, -(reading @ J))
        return J if model_context is self._context else None  # the tare's scratch context is at x already

    @classmethod
    def from_config(cls, arm, config: SensorConfig, *, feedforward_model=None,
                    x_measured_is_plant_state: bool = False) -> "ForceSensorModel":  # fmt: skip
        """The sensor of a scenario's `sensor` section (with `feedforward_model`, an Arm: also the
        servo's force feedforward, output `tau_feedforward`; `x_measured_is_plant_state`: as the
        constructor's)."""
        c = config
        return cls(
            arm, period_s=c.period_s, cutoff_hz=c.cutoff_hz, tare=c.tare, bias=c.bias, noise_std=c.noise_std,
            range_=c.range, fault=c.fault, fault_window_s=c.fault_window_s, feedforward_model=feedforward_model,
            x_measured_is_plant_state=x_measured_is_plant_state,
        )  # fmt: skip

    def weight_S(self, q) -> np.ndarray:
        """G_S (6: torque N·m, force N): the weight of the bodies beyond the sensor at
        configuration q (rad), about the origin of S and expressed in S: their spatial inertia
        about So in S times gravity's spatial acceleration in S, [0; R_SW g_W] (in closed form of
        the joint beyond the weld, `sensor_tare.OutboardWeight`, where it holds)."""
        self._plant.SetPositions(self._context, *self._instance_args, q)
        return self._weight_S_at_scratch(q)

    def _weight_S_at_scratch(self, q, J=None) -> np.ndarray:
        """`weight_S` at the configuration q of the scratch context; J: S's spatial Jacobian there,
        in S, if computed already. Where gravity is along the first joint's axis g_S is k times
        that joint's column of J (computed here otherwise, so every route has the same arithmetic)."""
        plant, context, S = self._plant, self._context, self._frame_S
        if self._axis_weight is not None:
            if J is None:
                J = plant.CalcJacobianSpatialVelocity(context, JacobianWrtVariable.kV, S, self._zero_3,
                                                      plant.world_frame(), S)  # fmt: skip
            return self._axis_weight(J[:3, self._axis_column], q)
        g_S = self._g_W @ S.CalcRotationMatrixInWorld(context).matrix()  # R_WSᵀ g_W
        if self._weight is not None:
            return self._weight(g_S, q)
        M = plant.CalcSpatialInertia(context, S, self._outboard)  # about So, in S
        return (M * SpatialAcceleration(self._zero_3, g_S)).get_coeffs()

    def true_wrench(self, context) -> np.ndarray:
        """−F_C_S − G_S from the plant's current reaction forces (no bias, noise, filter)."""
        return self._true_wrench(context, self._x_port.Eval(context), None)

    def _true_wrench(self, context, x, J) -> np.ndarray:
        """`true_wrench` at x_measured `x`; J: S's Jacobian at x, the scratch context there (or None)."""
        reaction = self._reaction_port.Eval(context)[self._joint_index].get_coeffs()
        if not self._tare:
            return -reaction
        if J is None:
            return -(reaction + self.weight_S(x[: self._n]))
        return -(reaction + self._weight_S_at_scratch(x, J))  # = −F_C_S − G_S exactly

    def _sample(self, context, discrete_state):
        if context is self._bound_context:
            return self._sample_on_plant(context, discrete_state)
        # Drake starts an update from the current values: `value` holds the last reading, written in place.
        value = discrete_state.get_mutable_value(self._state)
        x = self._x_port.Eval(context)
        J = None if self._feedforward is None else self._write_feedforward(discrete_state, value, x)
        if self._fault:
            start, end = self._fault_window
            if start <= context.get_time() < end:
                if self._fault == "dropout":
                    value[:] = 0.0
                return  # stuck: the reading keeps its last value
        reading = self._true_wrench(context, x, J)
        if self._has_bias:
            reading += self._bias
        if self._noise_std is not None:
            reading += self._noise_std * self._noise_port.Eval(context)
        if self._alpha != 1.0:
            reading = value + self._alpha * (reading - value)
        if self._range is not None:
            reading = np.clip(reading, -self._range, self._range)
        value[:] = reading

    def _sample_on_plant(self, context, discrete_state):
        """`_sample` on the plant's context (`read_plant_context`): x and its kinematics are the
        plant's; the arithmetic of the scratch path, in fewer Python steps."""
        value = discrete_state.get_mutable_value(self._state)
        index, plant, _, S, W, _ = self._feedforward
        J = plant.CalcJacobianSpatialVelocity(self._plant_context, JacobianWrtVariable.kV, S, self._zero_3, W, S)
        discrete_state.set_value(index, -(value @ J))
        weight = self._axis_weight(J[:3, self._axis_column], self._x_view)
        reading = -(self._reaction_port.Eval(context)[self._joint_index].get_coeffs() + weight)
        if self._alpha == 1.0:
            value[:] = reading
        else:
            value += self._alpha * (reading - value)


def ideal_reading(arm, pushes, t_s: np.ndarray, q_rad: np.ndarray) -> np.ndarray:
    """The applied pushes as an ideal, tared sensor in static equilibrium would read them: the
    wrench (torque N·m, force N) about the sensor origin, in the sensor frame S, at each time of
    `t_s` with the arm at the matching row of `q_rad` (zeros for a model without a sensor).
    S turns with the wrist, so a push fixed in the world turns in S."""
    wrench = np.zeros((len(t_s), 6))
    if arm.sensor_frame is None or not pushes:
        return wrench
    plant, context, body = arm.plant, arm.context, arm.last_body.body_frame()
    directions = [push_direction_W(p) for p in pushes]
    for i, (t, q) in enumerate(zip(t_s, q_rad)):
        plant.SetPositions(context, *arm.instance_args, q)
        X_WS, X_WB = arm.sensor_frame.CalcPoseInWorld(context), body.CalcPoseInWorld(context)
        R_SW = X_WS.rotation().inverse().matrix()
        for push, u in zip(pushes, directions):
            f_W = push_magnitude_N(push, float(t)) * u
            r_W = X_WB.multiply(np.asarray(push.point_m, float)) - X_WS.translation()
            wrench[i] += np.concatenate([R_SW @ np.cross(r_W, f_W), R_SW @ f_W])
    return wrench
