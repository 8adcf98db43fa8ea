"""The paper's control scheme as a Drake diagram, built from a `Scenario`.

    KernelTrajectorySource --x_desired, a_desired--> ServoWithCorrections --tau--> MultibodyPlant
       ^ q_measured (online anchors)                  ^ x_measured   ^ wrench_sensor   |    ^ pushes
       '---------------------- plant state ------------'              |                 |    '-- PushSource
    plant reaction forces, state --> ForceSensorModel ------------'                 |
    plant state / x_desired --> OrientationErrorMonitor (measured / theoretical) --> loggers

`build_diagram(scenario)` returns the diagram and `Handles` to its named systems and loggers;
`simulate(scenario)` runs it and returns a `kernel_drake.results.Run` of the logged signals.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from pydrake.common import RandomDistribution, RandomGenerator
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import Diagram, DiagramBuilder, OutputPort, TriggerType
from pydrake.systems.primitives import ConstantVectorSource, Demultiplexer, LogVectorOutput, RandomSource

from kernel_drake.arm import Arm, ArmModelError, add_arm, quiet_continuous_joint_limits
from kernel_drake.baselines import PseudoInverseNullSpaceSource
from kernel_drake.force_aware import ForceAwareKernelLaw
from kernel_drake.force_aware_source import ForceAwareTrajectorySource
from kernel_drake.force_sensor import ForceSensorModel
from kernel_drake.kernel_law import LinearKernelLaw
from kernel_drake.kernel_source import AnchoredTrajectorySource, KernelTrajectorySource
from kernel_drake.monitor import OrientationErrorMonitor
from kernel_drake.pushes import PushSource
from kernel_drake.recording import add_visualization
from kernel_drake.results import KINDS, Run
from kernel_drake.scenario import Scenario, ScenarioError
from kernel_drake.sensibility import SingularConfigurationError
from kernel_drake.servo import ServoGains, ServoWithCorrections
from kernel_drake.watchdog import Watchdog


@dataclass(kw_only=True)
class Handles:
    """Named parts of a built diagram."""

    arm: Arm
    source: AnchoredTrajectorySource
    servo: ServoWithCorrections
    sensor: ForceSensorModel | None
    push: PushSource | None
    monitors: dict
    loggers: dict
    gains: ServoGains
    X_ref: object
    q0: np.ndarray
    extra: dict = field(default_factory=dict)

    @property
    def plant(self):
        return self.arm.plant


def _add_arm(*, builder: DiagramBuilder, scenario: Scenario, source: str) -> Arm:
    """The arm's plant (continuous) and SceneGraph; a model error names the `arm.model` field."""
    a = scenario.arm
    try:
        return add_arm(builder=builder, **a.model_arguments())
    except ArmModelError as error:
        raise ScenarioError(f"{source}: arm.model: {error}") from None


def _add_trajectory_source(
    *, builder: DiagramBuilder, scenario: Scenario, arm: Arm, q0, independent, X_ref, source: str
) -> AnchoredTrajectorySource:
    """The kernel source of the paper (or the pseudo-inverse baseline), named "kernel_source"."""
    k = scenario.kernel
    hold = dict(min_singular_value=k.min_singular_value, limit_margin_rad=k.limit_margin_rad)
    if k.law == "force_aware":
        return _add_force_aware_source(builder=builder, scenario=scenario, arm=arm, q0=q0, independent=independent,
                                       X_ref=X_ref, source=source, hold=hold)  # fmt: skip
    law = LinearKernelLaw(arm, independent, k.rate_rad_per_s, **hold)
    try:
        if k.method == "pseudoinverse":
            system = PseudoInverseNullSpaceSource(
                law,
                q0=q0,
                X_ref=X_ref,
                period_s=scenario.servo.period_s,
                task_gain_per_s=k.task_gain_per_s,
                feedback=k.feedback,
            )
        else:
            system = KernelTrajectorySource(
                law, q0=q0, X_ref=X_ref, period_s=k.period_s, anchor=k.anchor,
                manifold_iterations=k.manifold_iterations, integration=k.integration,
                pose_feedback_gain_per_s=k.pose_feedback_gain_per_s,
            )  # fmt: skip
    except SingularConfigurationError as error:
        raise ScenarioError(f"{source}: arm.q0_rad: {error}") from None
    return builder.AddNamedSystem("kernel_source", system)


def _add_force_aware_source(
    *, builder: DiagramBuilder, scenario: Scenario, arm: Arm, q0, independent, X_ref, source: str, hold: dict
) -> ForceAwareTrajectorySource:
    """The kernel source with the force-aware law (`kernel.law: force_aware`), named "kernel_source";
    its `wrench_sensor` input is connected by `_connect_force_aware`."""
    k = scenario.kernel
    if arm.sensor_joint is None:
        raise ScenarioError(f"{source}: kernel.law: force_aware reads the force sensor, and "
                            f"{arm.model_path.name} has no 'ft_sensor' weld (see arm.sensor_between)")  # fmt: skip
    law = ForceAwareKernelLaw(arm, independent, k.rate_rad_per_s, k.force_aware, **hold)
    try:
        system = ForceAwareTrajectorySource(
            law, q0=q0, X_ref=X_ref, period_s=k.period_s, anchor=k.anchor, manifold_iterations=k.manifold_iterations,
            pose_feedback_gain_per_s=k.pose_feedback_gain_per_s,
        )  # fmt: skip
    except SingularConfigurationError as error:
        raise ScenarioError(f"{source}: arm.q0_rad: {error}") from None
    return builder.AddNamedSystem("kernel_source", system)


def _connect_force_aware(*, builder: DiagramBuilder, source_system, wrench: OutputPort) -> None:
    """The sensor's wrench to the force-aware source (no such input for the linear law)."""
    if isinstance(source_system, ForceAwareTrajectorySource):
        builder.Connect(wrench, source_system.GetInputPort("wrench_sensor"))


def _add_servo(
    *, builder: DiagramBuilder, scenario: Scenario, arm: Arm, q0, source_system: AnchoredTrajectorySource
) -> tuple[ServoWithCorrections, ServoGains]:
    """The servo with corrections, named "servo", and its gains (from the bandwidth rule at q0)."""
    v = scenario.servo
    gains = ServoGains.from_config(arm, q0, v)
    servo = builder.AddNamedSystem(
        "servo",
        ServoWithCorrections(
            arm,
            gains,
            period_s=v.period_s,
            gravity_compensation=v.gravity_compensation,
            force_feedforward=v.force_feedforward,
            null_space_stiffness_ratio=v.null_space_stiffness_ratio,
            kernel_basis=source_system.law.solve,
        ),
    )
    return servo, gains


def _add_sensor(
    *, builder: DiagramBuilder, scenario: Scenario, arm: Arm, source: str
) -> tuple[ForceSensorModel | None, OutputPort]:
    """The force sensor on the `ft_sensor` weld (named "force_sensor"), or zeros without one."""
    c, plant = scenario.sensor, arm.plant
    if arm.sensor_joint is None:
        if scenario.servo.force_feedforward != "none":
            raise ScenarioError(
                f"{source}: servo.force_feedforward: {arm.model_path.name} has no 'ft_sensor' weld "
                "(insert one with arm.sensor_between: [PARENT_LINK, CHILD_LINK], or set servo.force_feedforward: none)"
            )
        return None, builder.AddNamedSystem("no_sensor", ConstantVectorSource(np.zeros(6))).get_output_port()
    sensor = builder.AddNamedSystem("force_sensor", ForceSensorModel.from_config(arm, c))
    builder.Connect(plant.get_reaction_forces_output_port(), sensor.GetInputPort("reaction_forces"))
    builder.Connect(plant.get_state_output_port(), sensor.GetInputPort("x_measured"))
    if c.noise_std:
        noise = builder.AddNamedSystem(
            "force_sensor.noise", RandomSource(RandomDistribution.kGaussian, 6, sampling_interval_sec=c.period_s)
        )
        builder.Connect(noise.get_output_port(), sensor.GetInputPort("noise"))
    return sensor, sensor.GetOutputPort("wrench_sensor")


def _add_pushes(*, builder: DiagramBuilder, scenario: Scenario, arm: Arm) -> tuple[PushSource | None, OutputPort]:
    """The pushes on the last link (named "pushes") and the total push force in W (zeros without)."""
    if not scenario.pushes:  # nothing to apply: no Python call at every derivative evaluation
        return None, builder.AddNamedSystem("no_push", ConstantVectorSource(np.zeros(3))).get_output_port()
    push = builder.AddNamedSystem("pushes", PushSource(arm, scenario.pushes))
    builder.Connect(push.GetOutputPort("spatial_forces"), arm.plant.get_applied_spatial_force_input_port())
    return push, push.GetOutputPort("force_W")


def _connect_control_loop(*, builder: DiagramBuilder, arm: Arm, source_system, servo, wrench: OutputPort) -> None:
    """source → servo → plant, the plant state back to both, the sensor's wrench to the servo."""
    plant, n = arm.plant, arm.n
    state = plant.get_state_output_port()
    builder.Connect(state, servo.GetInputPort("x_measured"))
    builder.Connect(source_system.GetOutputPort("x_desired"), servo.GetInputPort("x_desired"))
    builder.Connect(source_system.GetOutputPort("a_desired"), servo.GetInputPort("a_desired"))
    builder.Connect(servo.GetOutputPort("tau"), plant.get_actuation_input_port())
    builder.Connect(wrench, servo.GetInputPort("wrench_sensor"))
    split = builder.AddNamedSystem("state_split", Demultiplexer([n, n]))
    builder.Connect(state, split.get_input_port())
    builder.Connect(split.get_output_port(0), source_system.GetInputPort("q_measured"))


def _add_monitors(*, builder: DiagramBuilder, arm: Arm, X_ref, source_system) -> dict:
    """The measured (plant state) and theoretical (x_desired) pose monitors, "monitor.<kind>"."""
    inputs = {"measured": arm.plant.get_state_output_port(), "theoretical": source_system.GetOutputPort("x_desired")}
    monitors = {}
    for kind in KINDS:
        monitors[kind] = builder.AddNamedSystem(f"monitor.{kind}", OrientationErrorMonitor(arm, X_ref))
        builder.Connect(inputs[kind], monitors[kind].get_input_port())
    return monitors


def _add_loggers(*, builder: DiagramBuilder, arm: Arm, source_system, servo, wrench, push_W, monitors,
                 period_s: float) -> dict:  # fmt: skip
    """A `LogVectorOutput` per logged signal, named "log.<name>", every `period_s`; and "log.anchors",
    the anchor at the end of every integrator step (C++ only: a periodic sample at an update's own
    time would come before the update, which Drake makes at the start of the next step)."""
    ports = {
        "x": arm.plant.get_state_output_port(),
        "x_desired": source_system.GetOutputPort("x_desired"),
        "anchor": source_system.GetOutputPort("anchor"),
        "kernel_direction": source_system.GetOutputPort("kernel_direction"),
        "tau": servo.GetOutputPort("tau"),
        "z": servo.GetOutputPort("z"),
        "saturated": servo.GetOutputPort("saturated"),
        "wrench_sensor": wrench,
        "push_W": push_W,
        **{f"{kind}.pose_error": monitors[kind].GetOutputPort("pose_error") for kind in KINDS},
    }
    loggers = {name: LogVectorOutput(port, builder, publish_period=period_s) for name, port in ports.items()}
    loggers["anchors"] = LogVectorOutput(ports["anchor"], builder, publish_triggers={TriggerType.kPerStep})
    for name, logger in loggers.items():
        logger.set_name(f"log.{name}")
    return loggers


def build_diagram(scenario: Scenario, meshcat=None, *, source: str = "<scenario>"):
    """Build the diagram of `scenario`; returns (diagram, Handles).

    Validates the scenario first (as the scripts do) and raises ScenarioError (one line: source,
    field, reason), also for what only the model can check.
    """
    scenario.validate(source)
    builder = DiagramBuilder()
    arm = _add_arm(builder=builder, scenario=scenario, source=source)
    q0 = scenario.arm.start(arm, source)
    independent = scenario.kernel.independent_indices(arm, source)
    X_ref = arm.tool_pose(q0)
    kernel = _add_trajectory_source(
        builder=builder, scenario=scenario, arm=arm, q0=q0, independent=independent, X_ref=X_ref, source=source
    )
    servo, gains = _add_servo(builder=builder, scenario=scenario, arm=arm, q0=q0, source_system=kernel)
    sensor, wrench = _add_sensor(builder=builder, scenario=scenario, arm=arm, source=source)
    push, push_W = _add_pushes(builder=builder, scenario=scenario, arm=arm)
    _connect_control_loop(builder=builder, arm=arm, source_system=kernel, servo=servo, wrench=wrench)
    _connect_force_aware(builder=builder, source_system=kernel, wrench=wrench)
    monitors = _add_monitors(builder=builder, arm=arm, X_ref=X_ref, source_system=kernel)
    loggers = _add_loggers(builder=builder, arm=arm, source_system=kernel, servo=servo, wrench=wrench,
                           push_W=push_W, monitors=monitors, period_s=scenario.log_period_s)  # fmt: skip
    extra = {}
    if meshcat is not None:
        extra = add_visualization(
            builder=builder, arm=arm, meshcat=meshcat, push_W=push_W, X_ref=X_ref, scenario=scenario
        )
    diagram = builder.Build()
    diagram.set_name("kernel_drake")
    return diagram, Handles(
        arm=arm,
        source=kernel,
        servo=servo,
        sensor=sensor,
        push=push,
        monitors=monitors,
        loggers=loggers,
        gains=gains,
        X_ref=X_ref,
        q0=q0,
        extra=extra,
    )


def make_simulator(scenario: Scenario, diagram: Diagram, handles: Handles) -> Simulator:
    """A simulator of the built diagram, at the start configuration, with the scenario's integrator."""
    simulator = Simulator(diagram)
    ApplySimulatorConfig(scenario.simulator, simulator)
    context = simulator.get_mutable_context()
    # The only random elements are the sensor noise sources: seeded from the scenario.
    diagram.SetRandomContext(context, RandomGenerator(scenario.random_seed))
    plant = handles.plant
    plant.SetPositions(plant.GetMyMutableContextFromRoot(context), handles.q0)
    return simulator


def run_built(scenario: Scenario, diagram: Diagram, handles: Handles) -> Run:
    """Run a built diagram for the scenario's duration; returns a `Run` of the logged signals.

    The `kernel_drake.watchdog` rules (a blow-up, a joint beyond its range or velocity limit, the
    tool beyond the scenario's tolerance, the wall-time budget) or a failure inside Drake stop the
    run early; the Run keeps the logs up to that moment and says why in `stats["stopped_early"]`.
    """
    simulator = make_simulator(scenario, diagram, handles)
    watchdog = Watchdog(diagram, handles, scenario.stop)
    simulator.set_monitor(watchdog)
    start = time.perf_counter()
    watchdog.start()
    failure = None
    try:
        with quiet_continuous_joint_limits():
            simulator.Initialize()
            simulator.AdvanceTo(scenario.duration_s)
    except RuntimeError as error:
        t = simulator.get_context().get_time()
        first = (str(error).strip().splitlines() or ["unknown error"])[0]
        failure = {"at_s": t, "criterion": "drake_error", "reason": f"the simulation failed at t = {t:.4g} s: {first}"}
    stop = failure or watchdog.stop or None
    stats = {"simulation_wall_time_s": time.perf_counter() - start, "stopped_early": stop}
    return Run.from_simulation(scenario, diagram, handles, simulator, stats=stats)


def simulate(scenario: Scenario, *, meshcat=None, source: str = "<scenario>"):
    """Build and run `scenario` for its duration; returns a `Run` of the logged signals."""
    return run_built(scenario, *build_diagram(scenario, meshcat, source=source))
