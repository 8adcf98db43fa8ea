"""SampledHardware: the drives and the sensor imperfections in one discrete event per sample.

`DriveDynamics` (delay ≥ 1 sample) and `SensorImperfections` (latency ≥ 1 sample) are both
discrete systems updated every servo period from t = 0; when the sensor samples at the servo's
period, this one LeafSystem does both updates in a single Python event (each Python call costs
~30 µs: it is what a realistic run pays for, `kernel_drake.hardware_benchmark`). The arithmetic is
theirs (`DriveDynamics.step_delayed`, `SensorImperfections.step`): the outputs are the same,
bit for bit, as with the two systems (`tests/test_hardware.py`).
"""

import numpy as np
from pydrake.systems.framework import LeafSystem

from kernel_drake.actuators import DriveDynamics
from kernel_drake.sensor_imperfections import SensorImperfections


def _initial(system: LeafSystem) -> list[np.ndarray]:
    context = system.CreateDefaultContext()
    return [context.get_discrete_state(i).get_value().copy() for i in range(context.num_discrete_state_groups())]


class SampledHardware(LeafSystem):
    """Inputs `tau_command` (n, N·m), `wrench` (6, from the sensor model) and, with drift or noise,
    `noise` (12, unit Gaussian); outputs `tau` (n, N·m, the drives' torque) and `wrench_sensor`
    (6: torque N·m, force N, in S), both discrete states."""

    def __init__(self, *, drives: DriveDynamics, sensor: SensorImperfections, period_s: float):
        super().__init__()
        if not (drives._k and sensor._k):
            raise ValueError("SampledHardware needs a drive delay and a sensor latency of at least one sample")
        self._drives, self._sensor = drives, sensor
        drive_work, drive_out = _initial(drives)
        sensor_work, sensor_out = _initial(sensor)
        self._command_port = self.DeclareVectorInputPort("tau_command", drive_out.size)
        self._wrench_port = self.DeclareVectorInputPort("wrench", 6)
        self._noise_port = self.DeclareVectorInputPort("noise", 12) if sensor._random else None
        self._drive_work = self.DeclareDiscreteState(drive_work)
        self._tau = self.DeclareDiscreteState(drive_out)
        self._sensor_work = self.DeclareDiscreteState(sensor_work)
        self._wrench = self.DeclareDiscreteState(sensor_out)
        self.DeclareStateOutputPort("tau", self._tau)
        self.DeclareStateOutputPort("wrench_sensor", self._wrench)
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=period_s, offset_sec=0.0, update=self._sample)

    def _sample(self, context, discrete_state):
        state = context.get_discrete_state()
        tau, drive_work = self._drives.step_delayed(state.get_value(self._drive_work),
                                                    self._command_port.Eval(context))  # fmt: skip
        noise = self._noise_port.Eval(context) if self._noise_port is not None else None
        wrench, sensor_work = self._sensor.step(state.get_value(self._sensor_work), self._wrench_port.Eval(context),
                                                noise)  # fmt: skip
        discrete_state.set_value(self._drive_work, drive_work)
        discrete_state.set_value(self._tau, tau)
        discrete_state.set_value(self._sensor_work, sensor_work)
        discrete_state.set_value(self._wrench, wrench)
