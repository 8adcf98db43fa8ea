"""SampledHardware: the drives and the sensor imperfections in one discrete event per sample.

`DriveDynamics` (delay ≥ 1 sample) and `SensorImperfections` (latency ≥ 1 sample) are both
discrete systems updated every servo period from t = 0; when the sensor samples at the servo's
period, this one LeafSystem does both updates in a single Python event (each Python call costs
~30 µs: it is what a realistic run pays for, `kernel_drake.hardware_benchmark`). The arithmetic is
theirs (`DriveDynamics.step_delayed`, `SensorImperfections.step`): the outputs are the same,
bit for bit, as with the two systems (`tests/test_sampled_hardware.py`).

The sensor's unit Gaussian draws (drift, then noise) are those of a Drake `RandomSource` seeded by
the scenario (`Diagram.SetRandomContext`), but that source's update is an unrestricted one (it
copies the whole diagram state and invalidates every cache, every sample). So the source in the
diagram only holds the seeded generator (it samples never: `HOLDER_PERIOD_S`), and before a run
`noise_table` draws from a copy of its state, in C++, the numbers it would have given at
t = 0, T, 2T, …; `set_noise` puts them in this system's context (an abstract parameter), read
at each sample (at t_i the (i+1)-th: the source's update at t_i came before the discrete ones):
the same numbers, no unrestricted update.
"""

import numpy as np
from pydrake.common import RandomDistribution
from pydrake.common.value import AbstractValue
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import LogVectorOutput, RandomSource

from kernel_drake.actuators import DriveDynamics
from kernel_drake.sensor_imperfections import SensorImperfections

HOLDER_PERIOD_S = 1e9  # the period of the RandomSource that only holds the seeded generator


def noise_table(source: RandomSource, source_context, *, period_s: float, samples: int) -> np.ndarray:
    """(samples × size) the unit Gaussian draws a RandomSource in the state of `source_context`
    (seeded, before any update) gives at t = 0, T, … with sampling interval T = `period_s`."""
    builder = DiagramBuilder()
    copy = builder.AddSystem(RandomSource(RandomDistribution.kGaussian, source.get_output_port().size(),
                                          sampling_interval_sec=period_s))  # fmt: skip
    log = LogVectorOutput(copy.get_output_port(), builder, publish_period=period_s)
    simulator = Simulator(builder.Build())
    context = copy.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    context.get_mutable_abstract_state(0).SetFrom(source_context.get_abstract_state(0))
    context.SetDiscreteState(source_context.get_discrete_state_vector().get_value())
    simulator.AdvanceTo((samples - 1) * period_s)  # the log at t_i: the value the events at t_i see
    return log.FindLog(simulator.get_context()).data().T[:samples].copy()


def _initial(system: LeafSystem) -> list[np.ndarray]:
    context = system.CreateDefaultContext()
    return [context.get_discrete_state(i).get_value().copy() for i in range(context.num_discrete_state_groups())]


class SampledHardware(LeafSystem):
    """Inputs `tau_command` (n, N·m), `wrench` (6, from the sensor model); with drift or noise, the
    parameter `noise` (samples × 12, the scaled draws, `set_noise`); outputs `tau` (n, N·m, the drives' torque) and `wrench_sensor`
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
        self._period_s = period_s
        self._noise = self.DeclareAbstractParameter(AbstractValue.Make(np.zeros((0, 12)))) if sensor._random else None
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
        noise = None
        if self._noise is not None:
            # Drake applies unrestricted updates before discrete ones: at t_i the source had drawn its (i+1)-th.
            table = context.get_abstract_parameter(self._noise).get_value()
            i = round(context.get_time() / self._period_s) + 1
            if i >= len(table):
                raise RuntimeError(f"hardware.sampled: no sensor noise drawn for t = {context.get_time():g} s "
                                   "(set_noise before the run, for its duration)")  # fmt: skip
            noise = table[i]
        wrench, sensor_work = self._sensor.step(state.get_value(self._sensor_work), self._wrench_port.Eval(context),
                                                noise)  # fmt: skip
        discrete_state.set_value(self._drive_work, drive_work)
        discrete_state.set_value(self._tau, tau)
        discrete_state.set_value(self._sensor_work, sensor_work)
        discrete_state.set_value(self._wrench, wrench)

    @property
    def random(self) -> bool:
        return self._noise is not None

    def set_noise(self, context, source: RandomSource, source_context, duration_s: float) -> None:
        """The draws of `source` (seeded in `source_context`) over `duration_s` into `context` (this system's)."""
        samples = int(np.floor(duration_s / self._period_s + 1e-9)) + 2
        table = noise_table(source, source_context, period_s=self._period_s, samples=samples)
        context.get_mutable_abstract_parameter(self._noise).set_value(self._sensor.scaled(table))
