"""The all-C++ reference diagram: the same physical job as `kernel_drake.sim.builder.build_diagram`,
from Drake's C++ systems, tracking the desired trajectory one of our runs logged.

`desired_trajectory(run)` turns a run's logged x_desired into the trajectory to track,
`build_reference(scenario, trajectory)` builds the diagram (a `Reference`), and
`make_reference_simulator(scenario, reference)` gives a simulator at the scenario's start with
the scenario's integrator. `python -m benchmarks` times ours against it.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import MultibodyPlantConfig
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.controllers import InverseDynamics, PidController
from pydrake.systems.framework import Diagram, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import Adder, LogVectorOutput, TrajectorySource, ZeroOrderHold
from pydrake.trajectories import PiecewisePolynomial

from kernel_drake.robot.arm import Arm, add_arm
from kernel_drake.sim.scenario import Scenario
from kernel_drake.systems.force_sensor import ForceSensorModel
from kernel_drake.systems.pushes import PushSource
from kernel_drake.systems.servo import ServoGains

SENSORS = (None, "cpp", "python", "minimal")


@dataclass(frozen=True)
class Reference:
    """A built reference diagram and what it takes to run it and read it: the arm in it, the start
    q0 (rad), the state logger, the PD gains kp (N·m/rad) and kd (N·m·s/rad)."""

    diagram: Diagram
    arm: Arm
    q0: np.ndarray
    logger: object
    kp: np.ndarray
    kd: np.ndarray

    def q_rad(self, simulator: Simulator) -> np.ndarray:
        """The logged joint angles of a simulator of this diagram (one row per log sample)."""
        return self.logger.FindLog(simulator.get_context()).data()[: self.arm.n].T


def desired_trajectory(run) -> PiecewisePolynomial:
    """x_desired of one of our runs as a first-order hold over its log times."""
    samples = np.hstack([run.q_d_rad, run.v_d_rad_per_s]).T
    return PiecewisePolynomial.FirstOrderHold(run.t_s, samples)


def _pd_gains(arm: Arm, q0, scenario: Scenario) -> tuple[np.ndarray, np.ndarray]:
    """The servo's PD gains in N·m units: kp = Ī·K1, kd = Ī·K2 (ServoGains.from_rule)."""
    gains = ServoGains.from_config(arm, q0, scenario.servo)
    return gains.inertia * gains.K1, gains.inertia * gains.K2


def _add_servo(builder, *, arm: Arm, kp, kd, trajectory, period_s: float) -> None:
    """PidController(kp, 0, kd) on x_desired + gravity compensation, held at the servo period."""
    plant, n = arm.plant, arm.n
    state = plant.get_state_output_port()
    pid = builder.AddNamedSystem("reference.pid", PidController(kp, np.zeros(n), kd))
    gravity = builder.AddNamedSystem(
        "reference.gravity", InverseDynamics(plant, InverseDynamics.InverseDynamicsMode.kGravityCompensation)
    )
    total = builder.AddNamedSystem("reference.tau", Adder(2, n))
    source = builder.AddNamedSystem("reference.x_desired", TrajectorySource(trajectory))
    builder.Connect(state, pid.get_input_port_estimated_state())
    builder.Connect(source.get_output_port(), pid.get_input_port_desired_state())
    builder.Connect(state, gravity.get_input_port_estimated_state())
    builder.Connect(pid.get_output_port_control(), total.get_input_port(0))
    builder.Connect(gravity.get_output_port_generalized_force(), total.get_input_port(1))
    tau = total.get_output_port()
    if period_s > 0:
        hold = builder.AddNamedSystem("reference.zoh", ZeroOrderHold(period_s, n))
        builder.Connect(tau, hold.get_input_port())
        tau = hold.get_output_port()
    builder.Connect(tau, plant.get_actuation_input_port())


class MinimalSensor(LeafSystem):
    """The least a Python force sensor can do: every `period_s` a discrete update evaluates the
    plant's reaction forces and copies the wrench of one joint (the sensor weld's) into its state,
    [torque N·m, force N] of the joint's spatial force (its frame, as Drake reports it); logged."""

    def __init__(self, arm: Arm, period_s: float):
        super().__init__()
        indices = list(arm.plant.GetJointIndices())  # the port's order (Drake's joint ordinals)
        self._joint = indices.index(arm.sensor_joint.index()) if arm.sensor_joint is not None else len(indices) - 1
        self._reactions = self.DeclareAbstractInputPort(
            "reaction_forces", AbstractValue.Make([SpatialForce()] * len(indices))
        )
        self._state = self.DeclareDiscreteState(6)
        self.DeclareStateOutputPort("wrench", self._state)
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=period_s, offset_sec=0.0, update=self._sample)

    def _sample(self, context, discrete_state) -> None:
        wrench = self._reactions.Eval(context)[self._joint].get_coeffs()
        discrete_state.get_mutable_vector().SetFromVector(wrench)


def _add_sensor(builder, *, arm: Arm, scenario: Scenario, sensor: str) -> None:
    """A C++ hold of the reaction forces at the sensor period ("cpp"), our ForceSensorModel
    ("python"), or the minimal Python sensor ("minimal", its reading logged)."""
    plant, c = arm.plant, scenario.sensor
    if sensor == "minimal":
        floor = builder.AddNamedSystem("reference.minimal_sensor", MinimalSensor(arm, c.period_s))
        builder.Connect(plant.get_reaction_forces_output_port(), floor.get_input_port())
        LogVectorOutput(floor.get_output_port(), builder, publish_period=scenario.log_period_s).set_name(
            "reference.log.wrench"
        )
        return
    if sensor == "cpp":
        reactions = AbstractValue.Make([SpatialForce()] * plant.num_joints())
        hold = builder.AddNamedSystem("reference.sensor", ZeroOrderHold(c.period_s, reactions))
        builder.Connect(plant.get_reaction_forces_output_port(), hold.get_input_port())
        return
    model = builder.AddNamedSystem(
        "force_sensor",
        ForceSensorModel.from_config(arm, dataclasses.replace(c, noise_std=[])),  # nothing feeds its noise,
    )
    builder.Connect(plant.get_reaction_forces_output_port(), model.GetInputPort("reaction_forces"))
    builder.Connect(plant.get_state_output_port(), model.GetInputPort("x_measured"))


def build_reference(
    scenario: Scenario,
    trajectory: PiecewisePolynomial,
    *,
    push: bool = True,
    sensor: str | None = None,
    plant_config: MultibodyPlantConfig | None = None,
) -> Reference:
    """The same physical job as build_diagram(scenario), from Drake's C++ systems (and PushSource).

        TrajectorySource(x_d) --> PidController --+
        plant state ------------> PidController   +--> Adder --> ZeroOrderHold(servo period) --> plant
        plant state --> InverseDynamics(kGravityCompensation) --+

    PidController (kp = Ī·K1, ki = 0, kd = Ī·K2, exactly the servo's PD in N·m units) plus gravity
    compensation is our servo's law without eq. (7)'s corrections and without the sensor's force
    feedforward, for which Drake has no C++ system. InverseDynamicsController would compute
    M(q)(q̈_d + kp e + kd ė) + C(q, v)v − τ_g: a full inverse dynamics every evaluation, a
    different (coupled, state-dependent) gain, so not the same job.

    The push comes from our Python PushSource (Drake has no C++ time-varying spatial-force source);
    `push=False` leaves it out (pure C++). With `sensor="cpp"`, a ZeroOrderHold of the plant's
    reaction forces at the sensor period (an abstract-valued C++ hold) also samples the physics our
    ForceSensorModel reads: one forward and inverse dynamics pass per sample, what a sensor costs
    without Python. With `sensor="python"`, our ForceSensorModel itself reads them (its reading
    feeds nothing): the least any diagram with our Python sensor costs. With `sensor="minimal"`,
    `MinimalSensor` (one Python discrete update per sample copying one joint's reaction wrench,
    logged): the floor this design allows, the reference plus the one Python crossing per sample
    that a sensor in Python needs.

    `plant_config` is Drake's plant configuration, as `kernel_drake.sim.builder.Parts.plant_config`
    gives ours (None: the continuous plant).
    """
    if sensor not in SENSORS:
        raise ValueError(f"sensor: expected one of {SENSORS}, got {sensor!r}")
    builder = DiagramBuilder()
    arm = add_arm(builder=builder, plant_config=plant_config, **scenario.arm.model_arguments())
    plant = arm.plant
    if not np.array_equal(plant.MakeActuationMatrix(), np.eye(arm.n)):
        raise RuntimeError("the reference assumes one actuator per joint, in joint order")
    q0 = np.asarray(scenario.arm.q0_rad, float)
    kp, kd = _pd_gains(arm, q0, scenario)
    _add_servo(builder, arm=arm, kp=kp, kd=kd, trajectory=trajectory, period_s=scenario.servo.period_s)
    if push and scenario.pushes:
        pushes = builder.AddNamedSystem("pushes", PushSource(arm, scenario.pushes))
        builder.Connect(pushes.GetOutputPort("spatial_forces"), plant.get_applied_spatial_force_input_port())
    if sensor is not None:
        _add_sensor(builder, arm=arm, scenario=scenario, sensor=sensor)
    logger = LogVectorOutput(plant.get_state_output_port(), builder, publish_period=scenario.log_period_s)
    logger.set_name("reference.log.x")
    diagram = builder.Build()
    diagram.set_name("reference")
    return Reference(diagram, arm, q0, logger, kp, kd)


def make_reference_simulator(scenario: Scenario, reference: Reference) -> Simulator:
    """A simulator of the reference diagram at the start q0, with the scenario's integrator."""
    simulator = Simulator(reference.diagram)
    ApplySimulatorConfig(scenario.simulator.drake(), simulator)
    plant = reference.arm.plant
    plant.SetPositions(plant.GetMyMutableContextFromRoot(simulator.get_mutable_context()), reference.q0)
    return simulator
