"""Wiring the `hardware:` imperfections into the diagram (`kernel_drake.sim.builder` calls `add_hardware`).

    plant state --> encoders (compiled: C++) --x_measured--> servo, kernel source, sensor tare
    plant state --> JointFriction (compiled: C++) --> plant applied generalized force
    servo tau --> DriveDynamics --> plant actuation
    ForceSensorModel wrench --> SensorImperfections (+ RandomSource) --> servo
    (delayed drives and a late sensor at the servo's period: both in one SampledHardware, all C++)
    servo's model: the plant, or `kernel_drake.systems.hardware.model_error.model_arm`; payload: in the plant's context

With an ideal `hardware:` section nothing is added: the ports are the plant's own, the model is
the arm, and the diagram is the one without hardware.
"""

from dataclasses import dataclass, field

import numpy as np
from pydrake.common import RandomDistribution
from pydrake.systems.framework import DiagramBuilder, InputPort, OutputPort
from pydrake.systems.primitives import ConstantVectorSource, Multiplexer, RandomSource

from kernel_drake.config import ScenarioError, scenario_error
from kernel_drake.robot.arm import Arm, load_arm
from kernel_drake.systems.hardware.actuators import DriveDynamics
from kernel_drake.systems.hardware.config import HardwareConfig, ModelErrorConfig, check_joint_lists
from kernel_drake.systems.hardware.encoders import add_encoders
from kernel_drake.systems.hardware.friction import (
    MAX_STEP_FRACTION,
    JointFriction,
    compiled,
    smoothing_for,
    stiffness_ratio,
)
from kernel_drake.systems.hardware.model_error import add_payload, model_arm, unknown_links
from kernel_drake.systems.hardware.profile import explicit
from kernel_drake.systems.hardware.sampled import HOLDER_PERIOD_S, SampledHardware
from kernel_drake.systems.hardware.sensor_imperfections import SensorImperfections


@dataclass(kw_only=True)
class HardwareParts:
    """What `add_hardware` added: the explicit config, the servo's model, the controller's state
    port, the servo torque's destination, the systems by name, the model errors drawn, and the
    joint friction's law (`JointFriction`, None without friction): the friction the servo's model
    knows (`servo.friction_feedforward`), the values the plant's friction has (identified friction)."""

    config: HardwareConfig
    model: Arm
    x_measured: OutputPort
    actuation: InputPort
    systems: dict = field(default_factory=dict)
    model_errors: dict = field(default_factory=dict)
    friction: JointFriction | None = None

    def set_true_parameters(self, arm: Arm, plant_context) -> None:
        """The unmodelled payload in the true plant's context (before a run)."""
        add_payload(arm, plant_context, self.config.model_error)

    def draw_noise(self, root_context, duration_s: float) -> None:
        """The sensor's draws for a run of `duration_s` into SampledHardware's noise source (after
        Diagram.SetRandomContext; nothing to do without SampledHardware noise)."""
        sampled, source = self.systems.get("sensor"), self.systems.get("sensor.noise")
        if isinstance(sampled, SampledHardware) and sampled.random:
            sampled.set_noise(source, source.GetMyContextFromRoot(root_context), duration_s)


def _model_only(config: ModelErrorConfig) -> ModelErrorConfig:
    """The part of the model error that changes the servo's model (not the payload)."""
    return ModelErrorConfig(mass_error_bound=config.mass_error_bound, com_error_bound_m=config.com_error_bound_m,
                            inertia_error_bound=config.inertia_error_bound, mass_error=dict(config.mass_error))  # fmt: skip


def _add_friction(builder, scenario, arm: Arm, q0, config):
    f, h = config.friction, scenario.simulator.max_step_size
    n = arm.n
    coulomb = np.asarray(f.coulomb_Nm or np.zeros(n), float)
    breakaway = coulomb + np.asarray(f.stribeck_Nm or np.zeros(n), float)
    viscous = np.asarray(f.viscous_Nm_s_per_rad or np.zeros(n), float)
    arm.plant.SetPositions(arm.context, *arm.instance_args, q0)
    M = arm.plant.CalcMassMatrix(arm.context)[:n, :n]
    eps = f.smoothing_velocity_rad_per_s or smoothing_for(breakaway, M, h)
    ratio = stiffness_ratio(breakaway, np.ones(n) * eps, viscous, M, h)
    if ratio > MAX_STEP_FRACTION:
        raise scenario_error("hardware.friction.smoothing_velocity_rad_per_s", f"the friction's slope "
                             f"is too stiff for the integrator step (h·λ_max(M⁻¹D) = {ratio:.3g} > "
                             f"{MAX_STEP_FRACTION:g}): a larger ε, or 0 to choose it")  # fmt: skip
    law = JointFriction(coulomb_Nm=coulomb, stribeck_Nm=breakaway - coulomb,
                        stribeck_velocity_rad_per_s=f.stribeck_velocity_rad_per_s, viscous_Nm_s_per_rad=viscous,
                        smoothing_rad_per_s=eps)  # fmt: skip
    friction = builder.AddNamedSystem("hardware.friction", compiled(law))
    builder.Connect(arm.state_output_port, friction.get_input_port())
    builder.Connect(
        _on_the_arm(builder, arm, friction.get_output_port()), arm.plant.get_applied_generalized_force_input_port()
    )
    return friction, law


def _on_the_arm(builder, arm: Arm, tau_port) -> OutputPort:
    """The arm's generalized force `tau_port` (n) as the plant's: zeros appended for a contact world's
    movable bodies (their degrees of freedom follow the arm's), the port itself without them."""
    extra = arm.plant.num_velocities() - arm.n
    if not extra:
        return tau_port
    mux = builder.AddNamedSystem("hardware.generalized_force", Multiplexer([arm.n, extra]))
    zeros = builder.AddNamedSystem("hardware.world_zeros", ConstantVectorSource(np.zeros(extra)))
    builder.Connect(tau_port, mux.get_input_port(0))
    builder.Connect(zeros.get_output_port(), mux.get_input_port(1))
    return mux.get_output_port()


def _arm_alone(scenario, arm: Arm) -> Arm:
    """The servo's ideal model: the arm itself, or, when the plant holds more than the arm (a contact
    world's movable bodies), the arm's model alone (the servo models the arm, not the world)."""
    return arm if arm.plant.num_positions() == arm.n else load_arm(**scenario.arm.model_arguments())


def _check(scenario, arm: Arm, config: HardwareConfig) -> None:
    check_joint_lists(config, arm.n)
    unknown = unknown_links(arm, config.model_error)
    if unknown:
        raise scenario_error(f"hardware.model_error.mass_error.{unknown[0]}", f"no moving link of that name "
                             f"in {arm.model_path.name}")  # fmt: skip
    sampled = [p for p in ("sensor", "actuators", "encoders") if not getattr(config, p).is_ideal()]
    if sampled and scenario.servo.period_s <= 0:
        raise scenario_error(f"hardware.{sampled[0]}", "needs a sampled servo (servo.period_s > 0)")


def add_hardware(*, builder: DiagramBuilder, scenario, arm: Arm, q0) -> HardwareParts:
    """The encoders, friction and drives of `scenario.hardware` (profile expanded), and the
    servo's model; raises ScenarioError for what only the model can check."""
    config = explicit(scenario.hardware, arm)
    _check(scenario, arm, config)
    plant, T = arm.plant, scenario.servo.period_s
    parts = HardwareParts(config=config, model=_arm_alone(scenario, arm), x_measured=arm.state_output_port,
                          actuation=plant.get_actuation_input_port())  # fmt: skip
    if _model_only(config.model_error) != ModelErrorConfig():
        try:
            parts.model, parts.model_errors = model_arm(scenario.arm, _model_only(config.model_error), config.seed)
        except RuntimeError as error:  # Drake refusing an inertia: cannot happen within the bounds
            raise ScenarioError(f"hardware.model_error: {str(error).splitlines()[0]}") from None
    if not config.encoders.is_ideal():
        encoders = add_encoders(builder=builder, state=arm.state_output_port,
                                counts_per_revolution=config.encoders.counts_per_revolution, period_s=T)  # fmt: skip
        parts.x_measured, parts.systems["encoders"] = encoders.get_output_port(), encoders
    if not config.friction.is_ideal():
        parts.systems["friction"], parts.friction = _add_friction(builder, scenario, arm, q0, config)
    a = config.actuators
    if not a.is_ideal():
        # The servo's torque at the start, at rest: its model's weight (N·m).
        tau0 = parts.model.gravity_torque_Nm(q0) if scenario.servo.gravity_compensation else np.zeros(arm.n)
        drives = DriveDynamics(n=arm.n, period_s=T, delay_samples=a.delay_samples, time_constant_s=a.time_constant_s,
                               torque_resolution_Nm=a.torque_resolution_Nm,
                               initial_torque_Nm=tau0)  # fmt: skip
        if a.delay_samples and config.sensor.latency_samples and scenario.sensor.period_s == T:
            drives = SampledHardware(drives=drives, sensor=_sensor_imperfections(scenario, config), period_s=T)
            if drives.random:  # the holder first: Drake seeds in order, and SampledHardware's AffineSystems draw too
                parts.systems["sensor.noise"] = _noise_holder(builder, sampled=True, period_s=T)
            parts.systems["sensor"] = builder.AddNamedSystem("hardware.sampled", drives)
        else:
            builder.AddNamedSystem("hardware.drives", drives)
        builder.Connect(drives.GetOutputPort("tau"), plant.get_actuation_input_port())
        parts.actuation, parts.systems["drives"] = drives.GetInputPort("tau_command"), drives
    return parts


def _sensor_imperfections(scenario, config: HardwareConfig) -> SensorImperfections:
    s = config.sensor
    return SensorImperfections(period_s=scenario.sensor.period_s, latency_samples=s.latency_samples,
                               bias_drift_per_sqrt_s=s.bias_drift_per_sqrt_s, noise_std=s.noise_std,
                               resolution=s.resolution)  # fmt: skip


def _noise_holder(builder: DiagramBuilder, *, sampled: bool, period_s: float) -> RandomSource:
    """The sensor's seeded RandomSource (12: drift then noise): sampled every `period_s`, or, for
    SampledHardware (which draws its table from it before the run), never."""
    return builder.AddNamedSystem("hardware.sensor.noise", RandomSource(
        RandomDistribution.kGaussian, 12, sampling_interval_sec=HOLDER_PERIOD_S if sampled else period_s))  # fmt: skip


def add_sensor_imperfections(*, builder: DiagramBuilder, scenario, parts: HardwareParts,
                             wrench: OutputPort) -> OutputPort:  # fmt: skip
    """The wrench the servo gets: `wrench` through `SensorImperfections` (unchanged when ideal)."""
    s = parts.config.sensor
    if s.is_ideal():
        return wrench
    period = scenario.sensor.period_s
    system = parts.systems.get("sensor")  # the SampledHardware, or the system of its own
    if system is None:
        system = builder.AddNamedSystem("hardware.sensor", _sensor_imperfections(scenario, parts.config))
    builder.Connect(wrench, system.GetInputPort("wrench"))
    if (any(s.bias_drift_per_sqrt_s) or any(s.noise_std)) and not isinstance(system, SampledHardware):
        noise = _noise_holder(builder, sampled=False, period_s=period)
        builder.Connect(noise.get_output_port(), system.GetInputPort("noise"))
        parts.systems["sensor.noise"] = noise
    parts.systems["sensor"] = system
    return system.GetOutputPort("wrench_sensor")
