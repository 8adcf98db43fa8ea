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
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialForce
from pydrake.systems.framework import LeafSystem


def _cross(a, b):
    # np.cross costs ~10 µs on 3-vectors; this is called at the sensor rate.
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


class ForceSensorModel(LeafSystem):
    """Inputs `reaction_forces`, `body_poses` (from the plant) and, with noise, `noise` (6, unit
    Gaussian); output `wrench_sensor` (6: torque N·m, force N, in S)."""

    def __init__(self, arm, *, period_s: float, cutoff_hz: float = 0.0, tare: bool = True,
                 bias=(), noise_std=(), range_=(), fault: str = "", fault_window_s=()):
        super().__init__()
        if arm.sensor_joint is None:
            raise ValueError(f"{arm.model_path}: the model has no 'ft_sensor' weld for the force sensor")
        plant = arm.plant
        self._joint_index = int(arm.sensor_joint.index())  # the port is indexed by JointIndex
        frame_S = arm.sensor_frame
        self._carrier = int(frame_S.body().index())
        self._X_BS = frame_S.GetFixedPoseInBodyFrame()
        self._R_CS, self._p_CS = self._X_BS.rotation().matrix(), self._X_BS.translation()
        # The bodies beyond the sensor: those welded to the sensor's own body keep a fixed centre
        # of mass in S (summed once); the others (beyond joint 7) are looked up every sample.
        context = plant.CreateDefaultContext()
        self._fixed_mass, fixed_moment, self._moving = 0.0, np.zeros(3), []
        X_SB_carrier = self._X_BS.inverse()
        for body in arm.bodies_outboard_of_sensor():
            M = body.CalcSpatialInertiaInBodyFrame(context)
            if int(body.index()) == self._carrier:
                self._fixed_mass += M.get_mass()
                fixed_moment += M.get_mass() * X_SB_carrier.multiply(M.get_com())
            else:
                self._moving.append((int(body.index()), M.get_mass(), M.get_com()))
        self._fixed_moment_S = fixed_moment
        self._mass = self._fixed_mass + sum(m for _, m, _ in self._moving)
        self._g_W = plant.gravity_field().gravity_vector()
        self._tare = tare
        self._bias = np.asarray(bias, float) if len(bias) else np.zeros(6)
        self._noise_std = np.asarray(noise_std, float) if len(noise_std) else None
        self._range = np.asarray(range_, float) if len(range_) else None
        self._fault = fault
        self._fault_window = tuple(fault_window_s) if fault else (np.inf, np.inf)
        self._alpha = 1.0 - np.exp(-2.0 * np.pi * cutoff_hz * period_s) if cutoff_hz > 0 else 1.0

        self._reaction_port = self.DeclareAbstractInputPort(
            "reaction_forces", AbstractValue.Make([SpatialForce()] * plant.num_joints()))
        self._poses_port = self.DeclareAbstractInputPort(
            "body_poses", AbstractValue.Make([RigidTransform()] * plant.num_bodies()))
        self._noise_port = self.DeclareVectorInputPort("noise", 6) if self._noise_std is not None else None
        self._state = self.DeclareDiscreteState(6)
        self.DeclareStateOutputPort("wrench_sensor", self._state)
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=period_s, offset_sec=0.0, update=self._sample)

    def true_wrench(self, context) -> np.ndarray:
        """−F_C_S − G_S from the plant's current reaction forces (no bias, noise, filter)."""
        F = self._reaction_port.Eval(context)[self._joint_index]
        wrench = -np.concatenate([F.rotational(), F.translational()])
        if self._tare:
            # Plain numpy on the poses' matrices: pydrake's transform products cost ~2 µs a call.
            poses = self._poses_port.Eval(context)
            X_WC = poses[self._carrier]
            R_WC = X_WC.rotation().matrix()
            R_SW = (R_WC @ self._R_CS).T
            p_WS = X_WC.translation() + R_WC @ self._p_CS
            # Weight of the bodies beyond the sensor, in S: M·g at their common centre of mass.
            g_S = R_SW @ self._g_W
            moment = self._fixed_moment_S.copy()
            for index, m, p_BoBcm in self._moving:
                X_WB = poses[index]
                moment += m * (R_SW @ (X_WB.rotation().matrix() @ p_BoBcm + X_WB.translation() - p_WS))
            wrench[:3] -= _cross(moment, g_S)
            wrench[3:] -= self._mass * g_S
        return wrench

    def _measure(self, context) -> np.ndarray:
        reading = self.true_wrench(context) + self._bias
        if self._noise_std is not None:
            reading = reading + self._noise_std * self._noise_port.Eval(context)
        return reading

    def _saturate(self, reading):
        return reading if self._range is None else np.clip(reading, -self._range, self._range)

    def _sample(self, context, discrete_state):
        start, end = self._fault_window
        if start <= context.get_time() < end:
            if self._fault == "dropout":
                discrete_state.set_value(self._state, np.zeros(6))
            return  # stuck: the reading keeps its last value
        previous = context.get_discrete_state(self._state).get_value()
        filtered = previous + self._alpha * (self._measure(context) - previous)
        discrete_state.set_value(self._state, self._saturate(filtered))
