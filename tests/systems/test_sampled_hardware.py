"""SampledHardware: the delayed drives and the late sensor in one compiled update give, to rounding,
what the two Python systems of their own give, with the sensor's draws of a RandomSource taken
before the run (`kernel_drake.systems.hardware.sampled`)."""

import numpy as np
from pydrake.common import RandomDistribution
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import RandomSource, Sine, ZeroOrderHold

from kernel_drake.systems.hardware.actuators import DriveDynamics
from kernel_drake.systems.hardware.sampled import SampledHardware
from kernel_drake.systems.hardware.sensor_imperfections import SensorImperfections

T = 0.001


def _parts():
    drives = DriveDynamics(n=2, period_s=T, delay_samples=1, time_constant_s=1e-4, torque_resolution_Nm=[0.05, 0.0],
                           initial_torque_Nm=[0.3, -0.2])  # fmt: skip
    sensor = SensorImperfections(period_s=T, latency_samples=2, bias_drift_per_sqrt_s=[0.01] * 6,
                                 noise_std=[0.02] * 6, resolution=[0.01] * 6)  # fmt: skip
    return drives, sensor


def _held(builder, n: int, frequency: float):
    """A sine (n, amplitude 1.3) held every T, like the servo's and the sensor's outputs."""
    sine = builder.AddSystem(Sine(1.3 * np.ones(n), frequency * np.ones(n), np.zeros(n), n))
    hold = builder.AddSystem(ZeroOrderHold(T, n))
    builder.Connect(sine.get_output_port(0), hold.get_input_port())
    return hold.get_output_port()


def test_one_event_gives_what_the_drives_and_the_sensor_of_their_own_give():
    builder = DiagramBuilder()
    command, wrench = _held(builder, 2, 37.0), _held(builder, 6, 23.0)
    source = builder.AddSystem(RandomSource(RandomDistribution.kGaussian, 12, sampling_interval_sec=T))
    drives, sensor = (builder.AddSystem(s) for s in _parts())
    drives_model, sensor_model = _parts()
    merged = builder.AddSystem(SampledHardware(drives=drives_model, sensor=sensor_model, period_s=T))
    for system in (drives, merged):
        builder.Connect(command, system.GetInputPort("tau_command"))
    for system in (sensor, merged):
        builder.Connect(wrench, system.GetInputPort("wrench"))
    builder.Connect(source.get_output_port(), sensor.GetInputPort("noise"))  # merged: the draws, before the run
    simulator = Simulator(builder.Build())
    root = simulator.get_mutable_context()
    merged.set_noise(source, source.GetMyContextFromRoot(root), 0.06)
    rows = []
    for t in np.arange(1, 60) * T + 0.4 * T:
        simulator.AdvanceTo(t)
        root = simulator.get_context()
        rows.append([s.GetOutputPort(p).Eval(s.GetMyContextFromRoot(root)).copy()
                     for s, p in ((drives, "tau"), (merged, "tau"), (sensor, "wrench_sensor"),
                                  (merged, "wrench_sensor"))])  # fmt: skip
    tau, tau_merged, reading, reading_merged = (np.array(x) for x in zip(*rows))
    assert np.abs(tau).max() > 0.5 and np.ptp(reading) > 0.5, "the inputs should move the outputs"
    # The same arithmetic as expressions: equal to rounding (a quantisation step is 0.01 or 0.05, so a
    # flipped rounding would show as a difference of a whole step).
    np.testing.assert_allclose(
        tau_merged, tau, rtol=0, atol=1e-12, err_msg="the drives' torque differs in SampledHardware"
    )
    np.testing.assert_allclose(reading_merged, reading, rtol=0, atol=1e-12,
                               err_msg="the sensor's reading differs in SampledHardware")  # fmt: skip
