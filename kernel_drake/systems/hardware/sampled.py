"""SampledHardware: the delayed drives and the late sensor, sampled together, in C++.

`DriveDynamics` (delay ≥ 1 sample) and `SensorImperfections` (latency ≥ 1 sample) are discrete
systems updated every servo period from t = 0, in Python: ~35 µs an event, which was most of
what a realistic run paid over an ideal one (`benchmarks.hardware`). When the
sensor samples at the servo's period, this diagram does the same arithmetic with Drake's own
systems, so no Python runs per sample:

    tau_command --drives.quantiser--> drives (AffineSystem, period T) --> tau (n, N·m)
    wrench, noise --> sensor (AffineSystem, period T) --sensor.quantiser--> wrench_sensor (6)

The drive's lag (its mean over the period, and τ_out at the next sample) and the command delay
line, and the sensor's drift, noise and latency line, are linear updates (`drive_lag`,
`sensor_history`); the quantisers (`kernel_drake.systems.hardware.quantisation.quantiser`: round(v) = floor(v + 1/2),
the same as numpy's but at exact half steps) are SymbolicVectorSystems evaluated when their output
is read, at the samples. The drive's state is kept relative to the start torque τ0, so the default (zero)
state is the drives at rest holding τ0. The outputs equal `DriveDynamics.step_delayed`'s and
`SensorImperfections.step`'s to rounding (`tests/test_sampled_hardware.py`).

The sensor's unit Gaussian draws (drift, then noise) are those of a Drake `RandomSource` seeded by
the scenario (`Diagram.SetRandomContext`), but that source's update is an unrestricted one (it
copies the whole diagram state and invalidates every cache, every sample). So the source in the
diagram only holds the seeded generator (it samples never: `HOLDER_PERIOD_S`; it must come
before this diagram in the builder, as Drake seeds in order and an AffineSystem draws too), and
before a run `noise_table` draws from a copy of its state, in C++, the numbers it would have
given at t = 0, T, 2T, …; `set_noise` puts them, scaled, in this diagram's `sensor.noise`
TrajectorySource (a zero-order hold switching half a period before each sample; at t_i the
(i+1)-th draw: the source's update at t_i came before the discrete ones). The table belongs to
the system, not to a context: `kernel_drake.sim.builder.make_simulator` draws it for each simulator,
so two simulators of one diagram alive at once share the last one's draws. Without `set_noise`
the draws are zero; a run beyond the table keeps its last row.
"""

import numpy as np
from pydrake.common import RandomDistribution
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import (
    AffineSystem,
    LogVectorOutput,
    Multiplexer,
    RandomSource,
    TrajectorySource,
)
from pydrake.trajectories import PiecewisePolynomial

from kernel_drake.systems.hardware.actuators import DriveDynamics
from kernel_drake.systems.hardware.quantisation import quantiser
from kernel_drake.systems.hardware.sensor_imperfections import SensorImperfections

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


def _shift(blocks: int, size: int) -> np.ndarray:
    """The matrix taking [h_1 … h_blocks] (each `size`) to [h_2 … h_blocks, 0]."""
    return np.eye(blocks * size, k=size)


def drive_lag(drives: DriveDynamics, period_s: float) -> AffineSystem:
    """`DriveDynamics.step_delayed` as a discrete AffineSystem: input the quantised command (n),
    state [τ_out(t_i), the last k commands, the period's mean torque] relative to the start torque
    τ0 (so the default state, zero, is the drives at rest holding τ0), output the mean torque (n)."""
    n, k, w, decay = drives._n, drives._k, drives._mean_weight, drives._decay
    size = n * (k + 2)
    A, B = np.zeros((size, size)), np.zeros((size, n))
    buffer = slice(n, n * (k + 1))
    A[buffer, buffer] = _shift(k, n)  # the commands move up one place, the new one enters last
    B[n * k : n * (k + 1)] = np.eye(n)
    target_A, target_B = A[n : 2 * n].copy(), B[n : 2 * n].copy()  # the oldest command after the shift
    for row, weight in ((slice(0, n), decay), (slice(n * (k + 1), size), w)):
        A[row, :n] = weight * np.eye(n)
        A[row] += (1.0 - weight) * target_A
        B[row] = (1.0 - weight) * target_B
    c = np.tile(drives._tau0, k + 2)
    C = np.zeros((n, size))
    C[:, n * (k + 1) :] = np.eye(n)
    return AffineSystem(A, B, A @ c - c, C, np.zeros((n, n)), drives._tau0, period_s)


def sensor_history(sensor: SensorImperfections, period_s: float) -> AffineSystem:
    """`SensorImperfections.step` (latency k ≥ 1, before quantising) as a discrete AffineSystem: input
    [the sensor model's reading (6), the scaled draws (12)], state [drift, noise, the last k
    readings], output the reading k periods old (6)."""
    k = sensor._k
    size = 12 + 6 * k
    A, B = np.zeros((size, size)), np.zeros((size, 18))
    A[:6, :6] = np.eye(6)  # d_i = d_(i-1) + σ_d·√T·w_i
    B[:6, 6:12] = np.eye(6)
    B[6:12, 12:18] = np.eye(6)  # this period's σ_n·n_i
    A[12:, 12:] = _shift(k, 6)
    entering = slice(12 + 6 * (k - 1), size)  # r = reading + d + noise of the period that ends now
    B[entering, :6] = np.eye(6)
    A[entering, :12] = np.hstack([np.eye(6), np.eye(6)])
    C = np.zeros((6, size))
    C[:, 12:18] = np.eye(6)
    return AffineSystem(A, B, np.zeros(size), C, np.zeros((6, 18)), np.zeros(6), period_s)


class SampledHardware(Diagram):
    """Inputs `tau_command` (n, N·m), `wrench` (6, from the sensor model); outputs `tau` (n, N·m,
    the drives' torque) and `wrench_sensor` (6: torque N·m, force N, in S), both held over the period."""

    def __init__(self, *, drives: DriveDynamics, sensor: SensorImperfections, period_s: float):
        super().__init__()
        if not (drives._k and sensor._k):
            raise ValueError("SampledHardware needs a drive delay and a sensor latency of at least one sample")
        self._sensor, self._period_s = sensor, period_s
        builder = DiagramBuilder()
        lag = builder.AddNamedSystem("drives", drive_lag(drives, period_s))
        command = lag.get_input_port()
        if drives._resolution is not None:
            command = builder.AddNamedSystem("drives.quantiser", quantiser(drives._resolution)).get_input_port()
            builder.Connect(command.get_system().get_output_port(), lag.get_input_port())
        history = builder.AddNamedSystem("sensor", sensor_history(sensor, period_s))
        join = builder.AddNamedSystem("sensor.inputs", Multiplexer([6, 12]))
        self._noise = builder.AddNamedSystem("sensor.noise", TrajectorySource(PiecewisePolynomial(np.zeros((12, 1)))))
        builder.Connect(self._noise.get_output_port(), join.get_input_port(1))
        builder.Connect(join.get_output_port(), history.get_input_port())
        reading = history.get_output_port()
        if sensor._resolution is not None:
            quantise = builder.AddNamedSystem("sensor.quantiser", quantiser(sensor._resolution))
            builder.Connect(reading, quantise.get_input_port())
            reading = quantise.get_output_port()
        builder.ExportInput(command, "tau_command")
        builder.ExportInput(join.get_input_port(0), "wrench")
        builder.ExportOutput(lag.get_output_port(), "tau")
        builder.ExportOutput(reading, "wrench_sensor")
        builder.BuildInto(self)

    @property
    def random(self) -> bool:
        return self._sensor._random

    def set_noise(self, source: RandomSource, source_context, duration_s: float) -> None:
        """The scaled draws of `source` (seeded in `source_context`) over `duration_s` into the
        `noise` source: at t_i = i·T the (i+1)-th draw (module docstring)."""
        T = self._period_s
        samples = int(np.floor(duration_s / T + 1e-9)) + 2  # t_0 … t_M, M = floor(duration / T), and one more
        table = self._sensor.scaled(noise_table(source, source_context, period_s=T, samples=samples))
        held = np.vstack([table[1:], table[-1:]])  # at t_i the (i+1)-th; the last break's column is unused
        breaks = (np.arange(samples) - 0.5) * T
        self._noise.UpdateTrajectory(PiecewisePolynomial.ZeroOrderHold(breaks, held.T))
