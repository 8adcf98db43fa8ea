"""The paper's control scheme as a Drake diagram, built from a `Scenario`.

    KernelTrajectorySource --x_desired, a_desired--> ServoWithCorrections --tau--> MultibodyPlant
       ^ q_measured (online anchors)                  ^ x_measured   ^ wrench_sensor   |    ^ pushes
       '---------------------- plant state ------------'              |                 |    '-- PushSource
    plant reaction forces, state --> ForceSensorModel ------------'                 |
    plant state / x_desired --> OrientationErrorMonitor (measured / theoretical) --> loggers

The source's x_desired reaches the servo, the theoretical monitor and the log through "x_desired",
the same formula in C++ on the source's anchor (`AnchoredTrajectorySource.desired_state_system`);
the servo is a diagram of C++ systems around its model's Jacobian (`kernel_drake.systems.servo`).

`build_diagram(scenario)` returns the diagram and `Handles` to its named systems and loggers;
`simulate(scenario)` runs it and returns a `kernel_drake.sim.results.Run` of the logged signals.

`add_trajectory_source` adds the trajectory source a scenario asks for: the paper's kernel source (`kernel_drake.systems.kernel_source`), the pseudo-inverse baseline
(`kernel_drake.systems.baselines`), the drill's feed (`kernel_drake.systems.feed_source`) or the force-aware
kernel law (`kernel_drake.systems.force_aware_source`, with the sensor's wrench as an input; with a
drilling section `kernel_drake.systems.feed_source.ForceAwareFeedSource`) or the planned kernel law
(`kernel_drake.systems.planned_source`, the sensor's wrench as an input too; its sampled manifold
kept per process by `manifold_terms`).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import partial

import numpy as np
from pydrake.common import RandomDistribution, RandomGenerator
from pydrake.multibody.plant import ExternallyAppliedSpatialForceMultiplexer, MultibodyPlantConfig
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import Diagram, DiagramBuilder, OutputPort
from pydrake.systems.primitives import ConstantVectorSource, Demultiplexer, LogVectorOutput, Multiplexer, RandomSource

from kernel_drake.config import attached
from kernel_drake.kinematics import capacity, reach
from kernel_drake.kinematics.force_aware import ForceAwareKernelLaw
from kernel_drake.kinematics.kernel_law import LinearKernelLaw
from kernel_drake.kinematics.planned_law import PlannedKernelLaw
from kernel_drake.kinematics.sensibility import SingularConfigurationError
from kernel_drake.robot.arm import Arm, ArmModelError, add_arm, quiet_continuous_joint_limits
from kernel_drake.sim.hardware import HardwareParts, add_hardware, add_sensor_imperfections
from kernel_drake.sim.results import KINDS, Run
from kernel_drake.sim.scenario import Scenario, ScenarioError
from kernel_drake.sim.signal_logs import log_together
from kernel_drake.systems.baselines import PseudoInverseNullSpaceSource
from kernel_drake.systems.contact import Breakaway, ToolContactWrench, add_contact_world, check_contact_world
from kernel_drake.systems.contact_control import CartesianForceController
from kernel_drake.systems.drilling import DrillingResistance
from kernel_drake.systems.feed_source import FeedProfile, make_feed_source
from kernel_drake.systems.force_aware_source import ForceAwareTrajectorySource
from kernel_drake.systems.force_sensor import ForceSensorModel
from kernel_drake.systems.force_task import ForceAwareTaskSource, ForceTaskFeedSource
from kernel_drake.systems.kernel_source import AnchoredTrajectorySource, KernelTrajectorySource
from kernel_drake.systems.monitor import OrientationErrorMonitor
from kernel_drake.systems.planned_source import PlannedTrajectorySource
from kernel_drake.systems.pushes import PushConfig, PushSource
from kernel_drake.systems.servo import ServoGains, ServoWithCorrections
from kernel_drake.systems.watchdog import Watchdog
from kernel_drake.viz.recording import add_visualization


@dataclass(frozen=True)
class Parts:
    """What `build_diagram` builds the diagram's systems with, replaceable by a caller that measures
    another arrangement: the servo's class (constructed as `ServoWithCorrections` is), the push
    source's factory `(arm, push_configs) -> system`, and Drake's plant configuration (None: the
    continuous plant, time step 0)."""

    servo: Callable = ServoWithCorrections
    push_source: Callable = PushSource
    plant_config: MultibodyPlantConfig | None = None


DEFAULT_PARTS = Parts()
BREAKAWAY_PERIOD_S = 1e-3  # a breakable body's check on the continuous plant (the discrete one: its step)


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
    hardware: HardwareParts  # the imperfections (the plant's own ports and the arm as its model when ideal)
    extra: dict = field(default_factory=dict)

    @property
    def plant(self):
        return self.arm.plant


def _add_arm(*, builder: DiagramBuilder, scenario: Scenario, parts: Parts) -> Arm:
    """The arm's plant (the scenario's `plant` configuration unless `parts` gives one) and SceneGraph,
    with the scenario's contact world (`kernel_drake.systems.contact`) if it has one; a model error
    names the `arm.model` field."""
    a, contact = scenario.arm, scenario.contact
    config = parts.plant_config if parts.plant_config is not None else scenario.plant.drake()
    scene = partial(add_contact_world, config=contact) if contact.enabled else None
    try:
        return add_arm(builder=builder, plant_config=config, scene=scene, **a.model_arguments())
    except ArmModelError as error:
        raise ScenarioError(f"arm.model: {error}") from None


def _add_servo(
    *,
    builder: DiagramBuilder,
    scenario: Scenario,
    arm: Arm,
    q0,
    source_system: AnchoredTrajectorySource,
    model: Arm,
    parts: Parts,
    friction=None,
    feedforward_input: bool = False,
) -> tuple[ServoWithCorrections, ServoGains]:
    """The servo with corrections, named "servo", and its gains (from the bandwidth rule at q0);
    `model` is the servo's model of the arm (the arm itself, or its perturbed copy: `kernel_drake.systems.hardware.model_error`),
    `friction` its model of the joint friction (`HardwareParts.friction`), fed forward with `servo.friction_feedforward`."""
    v = scenario.servo
    extra = {"friction": friction} if v.friction_feedforward and friction is not None else {}
    gains = ServoGains.from_config(model, q0, v)
    if scenario.task.enabled and scenario.task.method != "kernel":  # kernel_drake.systems.contact_control
        axis_W = source_system.feed.axis_W
        controller = CartesianForceController(model, scenario.task.cartesian, q0=q0, axis_W=axis_W,
                                              period_s=v.period_s, known_push=scenario.task.known_push)  # fmt: skip
        return builder.AddNamedSystem("servo", controller), gains
    merged = {"feedforward_input": True} if feedforward_input else {}
    servo = builder.AddNamedSystem(
        "servo",
        parts.servo(
            model,
            gains,
            period_s=v.period_s,
            gravity_compensation=v.gravity_compensation,
            force_feedforward=v.force_feedforward,
            null_space_stiffness_ratio=v.null_space_stiffness_ratio,
            kernel_basis=source_system.law.solve,
            damping_feedforward=v.damping_feedforward,
            **extra,
            **merged,
        ),
    )
    return servo, gains


def _sensor_feeds_forward(*, scenario: Scenario, arm: Arm, hardware: HardwareParts, parts: Parts) -> bool:
    """Whether the sensor computes the servo's force feedforward in its sample (one Python entry
    point per sample for both): the design's servo, sampled at the sensor's period, the sensor-frame
    feedforward with r = 1, and the reading reaching the servo as the sensor gives it."""
    v = scenario.servo
    return (
        parts.servo is ServoWithCorrections
        and not (scenario.task.enabled and scenario.task.method != "kernel")  # a Cartesian law replaces it
        and arm.sensor_joint is not None
        and v.period_s > 0
        and v.period_s == scenario.sensor.period_s
        and v.force_feedforward == "sensor_frame"
        and v.null_space_stiffness_ratio == 1
        and hardware.config.sensor.is_ideal()
    )


def _add_sensor(
    *, builder: DiagramBuilder, scenario: Scenario, arm: Arm, hardware: HardwareParts, feedforward_model=None
) -> tuple[ForceSensorModel | None, OutputPort]:
    """The force sensor on the `ft_sensor` weld (named "force_sensor"), or zeros without one; its
    tare reads the joints from `hardware.x_measured` (the plant's state, or the encoders'); with
    `feedforward_model` (the servo's model) it also writes the servo's force feedforward."""
    c, plant = scenario.sensor, arm.plant
    if arm.sensor_joint is None:
        if scenario.servo.force_feedforward != "none":
            raise ScenarioError(
                f"servo.force_feedforward: {arm.model_path.name} has no 'ft_sensor' weld "
                "(insert one with arm.sensor_between: [PARENT_LINK, CHILD_LINK], or set servo.force_feedforward: none)"
            )
        return None, builder.AddNamedSystem("no_sensor", ConstantVectorSource(np.zeros(6))).get_output_port()
    sensor = builder.AddNamedSystem("force_sensor", ForceSensorModel.from_config(
        arm, c, feedforward_model=feedforward_model, x_measured_is_plant_state=hardware.config.encoders.is_ideal()
    ))  # fmt: skip
    builder.Connect(plant.get_reaction_forces_output_port(), sensor.GetInputPort("reaction_forces"))
    builder.Connect(hardware.x_measured, sensor.GetInputPort("x_measured"))
    if c.noise_std:
        noise = builder.AddNamedSystem(
            "force_sensor.noise", RandomSource(RandomDistribution.kGaussian, 6, sampling_interval_sec=c.period_s)
        )
        builder.Connect(noise.get_output_port(), sensor.GetInputPort("noise"))
    return sensor, sensor.GetOutputPort("wrench_sensor")


def _add_pushes(
    *, builder: DiagramBuilder, scenario: Scenario, arm: Arm, parts: Parts
) -> tuple[PushSource | None, OutputPort]:
    """The pushes on the last link (named "pushes") and the total push force in W (zeros without)."""
    if not scenario.pushes:  # nothing to apply: no Python call at every derivative evaluation
        return None, builder.AddNamedSystem("no_push", ConstantVectorSource(np.zeros(3))).get_output_port()
    push = builder.AddNamedSystem("pushes", parts.push_source(arm, scenario.pushes))
    return push, push.GetOutputPort("force_W")


def _add_drilling(*, builder: DiagramBuilder, scenario: Scenario, arm: Arm, X_ref, log_period_s: float) -> dict:
    """The drilling resistance (named "drilling", `kernel_drake.systems.drilling`, updated at the servo period)
    on the plant state, its log "log.drilling" and the feed profile; {} without a `drilling` section."""
    if not scenario.drilling.enabled:
        return {}
    period_s = scenario.servo.period_s or 0.001
    drilling = builder.AddNamedSystem(
        "drilling", DrillingResistance(arm, scenario.drilling, X_ref, update_period_s=period_s)
    )
    builder.Connect(arm.state_output_port, drilling.GetInputPort("x"))
    log = LogVectorOutput(drilling.GetOutputPort("drilling"), builder, publish_period=log_period_s)
    log.set_name("log.drilling")
    return {"drilling": drilling, "drilling_log": log, "feed": FeedProfile(X_ref, scenario.drilling)}


def _add_contact_truth(*, builder: DiagramBuilder, scenario: Scenario, arm: Arm, log_period_s: float) -> dict:
    """The plant's contact forces on the tool (named "contact_truth", `ToolContactWrench`) logged beside
    the sensor: "log.contact_force_W" (3, N, W) and "log.contact_wrench_S" (6, the sensor's layout);
    {} without a contact world."""
    if not scenario.contact.enabled:
        return {}
    truth = builder.AddNamedSystem("contact_truth", ToolContactWrench(arm))
    builder.Connect(arm.plant.get_contact_results_output_port(), truth.GetInputPort("contact_results"))
    builder.Connect(arm.state_output_port, truth.GetInputPort("x"))
    logs = {}
    for name, port in (("contact_force_W", "force_W"), ("contact_wrench_S", "wrench_S")):
        logs[name] = LogVectorOutput(truth.GetOutputPort(port), builder, publish_period=log_period_s)
        logs[name].set_name(f"log.{name}")
    return logs


def _add_contact_parts(*, builder: DiagramBuilder, scenario: Scenario, arm: Arm, source_system, loggers) -> dict:
    """The contact world's systems and logs: the contact truth, the force task's log "log.task", the
    bodies that give way (their log "log.breakaway"), into `loggers`; returns the extra handles."""
    loggers |= _add_contact_truth(builder=builder, scenario=scenario, arm=arm, log_period_s=scenario.log_period_s)
    if source_system.HasOutputPort("task"):  # the force task's contact instant, desired force, loss instant
        loggers["task"] = LogVectorOutput(source_system.GetOutputPort("task"), builder,
                                          publish_period=scenario.log_period_s)  # fmt: skip
        loggers["task"].set_name("log.task")
    extra = _add_breakaway(builder=builder, scenario=scenario, arm=arm)
    if extra:
        loggers["breakaway"] = extra["breakaway_log"]  # Run.extra_logs["breakaway"]
        loggers["breakaway_state"] = extra["breakaway_state_log"]  # Run.extra_logs["breakaway_state"]
    return extra


def _add_breakaway(*, builder: DiagramBuilder, scenario: Scenario, arm: Arm) -> dict:
    """The bodies that give way (named "breakaway", `Breakaway`, checked every plant step) and the
    log of their breaking instants, "log.breakaway"; {} without a breakable body."""
    if not any(body.breakaway_force_N > 0 for body in scenario.contact.bodies):
        return {}
    period_s = arm.plant.time_step() or BREAKAWAY_PERIOD_S
    breakaway = builder.AddNamedSystem("breakaway", Breakaway(arm.plant, arm.scene_graph, scenario.contact, period_s))
    builder.Connect(arm.plant.get_contact_results_output_port(), breakaway.GetInputPort("contact_results"))
    log = LogVectorOutput(breakaway.GetOutputPort("broken_at_s"), builder, publish_period=scenario.log_period_s)
    log.set_name("log.breakaway")
    joints = breakaway.joints
    states = builder.AddNamedSystem("breakaway.state", Multiplexer([2] * len(joints)))
    for i, joint in enumerate(joints):  # each body's [travel m, rate m/s] on its prismatic joint
        builder.Connect(arm.plant.get_state_output_port(joint.model_instance()), states.get_input_port(i))
    state_log = LogVectorOutput(states.get_output_port(), builder, publish_period=scenario.log_period_s)
    state_log.set_name("log.breakaway_state")
    return {"breakaway": breakaway, "breakaway_log": log, "breakaway_state_log": state_log}


def _connect_spatial_forces(*, builder: DiagramBuilder, arm: Arm, systems) -> None:
    """The `spatial_forces` of the systems (pushes, drilling; None: absent) into the plant, through an
    ExternallyAppliedSpatialForceMultiplexer when there are two or more."""
    ports = [system.GetOutputPort("spatial_forces") for system in systems if system is not None]
    if len(ports) == 1:
        builder.Connect(ports[0], arm.plant.get_applied_spatial_force_input_port())
    elif ports:
        mux = builder.AddNamedSystem("spatial_forces", ExternallyAppliedSpatialForceMultiplexer(len(ports)))
        for i, port in enumerate(ports):
            builder.Connect(port, mux.get_input_port(i))
        builder.Connect(mux.get_output_port(), arm.plant.get_applied_spatial_force_input_port())


def _add_x_desired(*, builder: DiagramBuilder, source_system) -> OutputPort:
    """The source's x_desired computed in C++ from its `anchor` (named "x_desired"), for the servo,
    the theoretical monitor and the log: the source's own port, with no Python per sample."""
    desired = builder.AddNamedSystem("x_desired", source_system.desired_state_system())
    builder.Connect(source_system.GetOutputPort("anchor"), desired.get_input_port())
    return desired.get_output_port()


def _connect_control_loop(*, builder: DiagramBuilder, arm: Arm, source_system, servo, wrench: OutputPort,
                          hardware: HardwareParts, x_desired: OutputPort, sensor=None) -> None:  # fmt: skip
    """source → servo → plant, the plant state back to both, the sensor's wrench to the servo
    (through `hardware`: the state as the encoders read it, the torque through the drives; the
    plant's own ports when it is ideal), and the sensor's force feedforward when it writes it."""
    if servo.HasInputPort("tau_feedforward"):
        builder.Connect(sensor.GetOutputPort("tau_feedforward"), servo.GetInputPort("tau_feedforward"))
    n = arm.n
    state = hardware.x_measured
    builder.Connect(state, servo.GetInputPort("x_measured"))
    builder.Connect(x_desired, servo.GetInputPort("x_desired"))
    builder.Connect(source_system.GetOutputPort("a_desired"), servo.GetInputPort("a_desired"))
    builder.Connect(servo.GetOutputPort("tau"), hardware.actuation)
    builder.Connect(wrench, servo.GetInputPort("wrench_sensor"))
    if servo.HasInputPort("task"):  # a Cartesian controller of the force task
        builder.Connect(source_system.GetOutputPort("task"), servo.GetInputPort("task"))
    split = builder.AddNamedSystem("state_split", Demultiplexer([n, n]))
    builder.Connect(state, split.get_input_port())
    builder.Connect(split.get_output_port(0), source_system.GetInputPort("q_measured"))


def _add_monitors(*, builder: DiagramBuilder, arm: Arm, X_ref, x_desired: OutputPort, reference_at=None) -> dict:
    """The measured (plant state) and theoretical (x_desired) pose monitors, "monitor.<kind>"
    (against X_ref, or the moving `reference_at(t)` of a drill's feed)."""
    inputs = {"measured": arm.state_output_port, "theoretical": x_desired}
    monitors = {}
    for kind in KINDS:
        monitors[kind] = builder.AddNamedSystem(
            f"monitor.{kind}", OrientationErrorMonitor(arm, X_ref, reference_at=reference_at)
        )
        builder.Connect(inputs[kind], monitors[kind].get_input_port())
    return monitors


def _add_loggers(*, builder: DiagramBuilder, arm: Arm, source_system, x_desired, servo, wrench, push_W,
                 period_s: float) -> dict:  # fmt: skip
    """The logged signals every `period_s`, by one logger named "log" (`log_together`: a `SignalLogger`
    per signal name); and "log.anchors", a `LogVectorOutput`,
    the anchor at every anchor update's time, which a periodic sample sees just before the update
    (Drake makes it at the start of the next step): each anchor is logged before it is replaced,
    and `Run.from_simulation` adds the last one from the final context."""
    # The saturation flags from the logged law after the run (`saturation_flags`), where the servo exports
    # it with its effort limits (`ServoWithCorrections`); else the flags themselves.
    after = servo.HasOutputPort("tau_unsaturated") and getattr(servo, "effort_limit_Nm", None) is not None
    flags = "tau_unsaturated" if after else "saturated"
    ports = {
        "x": arm.state_output_port,
        "x_desired": x_desired,
        "anchor": source_system.GetOutputPort("anchor"),
        "kernel_direction": source_system.GetOutputPort("kernel_direction"),
        "tau": servo.GetOutputPort("tau"),
        "z": servo.GetOutputPort("z"),
        flags: servo.GetOutputPort(flags),
        "wrench_sensor": wrench,
        "push_W": push_W,
    }  # the monitors' pose errors: from the x and x_desired logs (OrientationErrorMonitor.pose_errors)
    loggers = log_together(builder, ports, period_s=period_s, name="log")
    if source_system.update_period_s > 0:
        loggers["anchors"] = LogVectorOutput(ports["anchor"], builder, publish_period=source_system.update_period_s)
        loggers["anchors"].set_name("log.anchors")
    return loggers


def build_diagram(scenario: Scenario, meshcat=None, *, parts: Parts = DEFAULT_PARTS):
    """Build the diagram of `scenario`; returns (diagram, Handles).

    Validates the scenario first (as the `kernel-drake` command does) and raises ScenarioError (one line: the
    scenario's `source`, the field, the reason), also for what only the model can check. `parts`
    replaces systems the diagram is built with (a benchmark's arrangement); the default is the
    design's.
    """
    scenario.validate()
    with attached(scenario.source):
        return _build(scenario, meshcat, parts)


def _build(scenario: Scenario, meshcat, parts: Parts):
    """`build_diagram` past the validation."""
    builder = DiagramBuilder()
    arm = _add_arm(builder=builder, scenario=scenario, parts=parts)
    independent = scenario.kernel.independent_indices(arm)
    q0 = scenario.arm.start_q(arm, independent)
    X_ref = arm.tool_pose(q0)
    if scenario.contact.enabled:
        p_base_W = arm.base_frame.CalcPoseInWorld(arm.context).translation()
        check_contact_world(scenario.contact, p_base_W=p_base_W, X_WT_start=X_ref)
    kernel = add_trajectory_source(
        builder=builder, scenario=scenario, arm=arm, q0=q0, independent=independent, X_ref=X_ref
    )
    x_desired = _add_x_desired(builder=builder, source_system=kernel)
    hardware = add_hardware(builder=builder, scenario=scenario, arm=arm, q0=q0)
    feeds_forward = _sensor_feeds_forward(scenario=scenario, arm=arm, hardware=hardware, parts=parts)
    sensor, wrench = _add_sensor(builder=builder, scenario=scenario, arm=arm, hardware=hardware,
                                 feedforward_model=hardware.model if feeds_forward else None)  # fmt: skip
    wrench = add_sensor_imperfections(builder=builder, scenario=scenario, parts=hardware, wrench=wrench)
    push, push_W = _add_pushes(builder=builder, scenario=scenario, arm=arm, parts=parts)
    drilling = _add_drilling(
        builder=builder, scenario=scenario, arm=arm, X_ref=X_ref, log_period_s=scenario.log_period_s
    )
    _connect_spatial_forces(builder=builder, arm=arm, systems=(push, drilling.get("drilling")))
    # After every system that draws in Diagram.SetRandomContext (the noise sources, the hardware's):
    # the servo's corrections (a LinearSystem) draw too, so a seed keeps its noise.
    servo, gains = _add_servo(builder=builder, scenario=scenario, arm=arm, q0=q0, source_system=kernel,
                              model=hardware.model, parts=parts, friction=hardware.friction,
                              feedforward_input=feeds_forward)  # fmt: skip
    _connect_control_loop(builder=builder, arm=arm, source_system=kernel, servo=servo, wrench=wrench,
                          hardware=hardware, x_desired=x_desired, sensor=sensor)  # fmt: skip
    connect_force_aware(builder=builder, source_system=kernel, wrench=wrench)
    for system in (kernel, servo):  # the force task's known push (task.known_push)
        if system.HasInputPort("push_W"):
            builder.Connect(push_W, system.GetInputPort("push_W"))
    reference_at = drilling["feed"].reference if drilling else None
    monitors = _add_monitors(builder=builder, arm=arm, X_ref=X_ref, x_desired=x_desired, reference_at=reference_at)
    loggers = _add_loggers(builder=builder, arm=arm, source_system=kernel, x_desired=x_desired, servo=servo, wrench=wrench,
                           push_W=push_W, period_s=scenario.log_period_s)  # fmt: skip
    if drilling:
        loggers["drilling"] = drilling["drilling_log"]  # Run.extra_logs["drilling"] (drilling.COLUMNS)
    extra = dict(drilling) | _add_contact_parts(builder=builder, scenario=scenario, arm=arm, source_system=kernel,
                                                loggers=loggers)  # fmt: skip
    if meshcat is not None:
        extra |= add_visualization(
            builder=builder, arm=arm, meshcat=meshcat, push_W=push_W, X_ref=X_ref, scenario=scenario
        )
    diagram = builder.Build()
    diagram.set_name("kernel_drake")
    return diagram, Handles(arm=arm, source=kernel, servo=servo, sensor=sensor, push=push, monitors=monitors,
                            loggers=loggers, gains=gains, X_ref=X_ref, q0=q0, extra=extra, hardware=hardware)  # fmt: skip


def make_simulator(scenario: Scenario, diagram: Diagram, handles: Handles) -> Simulator:
    """A simulator of the built diagram, at the start configuration, with the scenario's integrator;
    the sensor's samples read its plant's context (`read_plant_context`)."""
    simulator = Simulator(diagram)
    ApplySimulatorConfig(scenario.simulator.drake(), simulator)
    context = simulator.get_mutable_context()
    # The only random elements are the sensor noise sources: seeded from the scenario.
    diagram.SetRandomContext(context, RandomGenerator(scenario.random_seed))
    plant = handles.plant
    plant.SetPositions(plant.GetMyMutableContextFromRoot(context), *handles.arm.instance_args, handles.q0)
    # The unmodelled payload, in the true plant only; the sensor's seeded draws, before the run.
    handles.hardware.set_true_parameters(handles.arm, plant.GetMyMutableContextFromRoot(context))
    handles.hardware.draw_noise(context, scenario.duration_s)
    handles.servo.latch(handles.servo.GetMyMutableContextFromRoot(context))
    read_plant_context(handles, context)
    if "breakaway" in handles.extra:  # the breakable bodies held (their joints locked) until they give way
        handles.extra["breakaway"].hold(context)
    return simulator


def read_plant_context(handles: Handles, root_context) -> None:
    """Let the sensor's samples read the plant's own context of `root_context`, a simulator's
    (`ForceSensorModel.read_plant_context`; nothing without a sensor)."""
    if handles.sensor is not None:
        handles.sensor.read_plant_context(root_context)


def run_built(scenario: Scenario, diagram: Diagram, handles: Handles) -> Run:
    """Run a built diagram for the scenario's duration; returns a `Run` of the logged signals.

    The `kernel_drake.systems.watchdog` rules (a blow-up, a joint beyond its range or velocity limit, the
    tool beyond the scenario's tolerance, the wall-time budget) or a failure inside Drake stop the
    run early; the Run keeps the logs up to that moment and says why in `stats["stopped_early"]`.
    """
    simulator = make_simulator(scenario, diagram, handles)
    watchdog = Watchdog(diagram, handles, scenario.stop)
    simulator.set_monitor(with_breakaway(watchdog, handles.extra.get("breakaway")))
    stats = advance_watched(simulator, watchdog, scenario.duration_s)
    return Run.from_simulation(scenario, diagram, handles, simulator, stats=stats)


def advance_watched(simulator: Simulator, watchdog: Watchdog, duration_s: float, *, initialize=None) -> dict:
    """Initialize (with `initialize`, Drake's InitializeParams, if given) and advance `simulator`,
    whose monitor calls `watchdog`, to `duration_s`; the run's stats: its wall time and why it
    stopped early (`run_built`), None if it did not."""
    start = time.perf_counter()
    watchdog.start()
    failure = None
    try:
        with quiet_continuous_joint_limits():
            simulator.Initialize() if initialize is None else simulator.Initialize(initialize)
            simulator.AdvanceTo(duration_s)
    except RuntimeError as error:
        t = simulator.get_context().get_time()
        first = (str(error).strip().splitlines() or ["unknown error"])[0]
        failure = {"at_s": t, "began_s": t, "criterion": "drake_error",
                   "reason": f"the simulation failed at t = {t:.4g} s: {first}"}  # fmt: skip
    return {"simulation_wall_time_s": time.perf_counter() - start, "stopped_early": failure or watchdog.stop or None}


def with_breakaway(watchdog: Watchdog, breakaway: Breakaway | None):
    """The simulator's monitor: the watchdog, after letting the broken bodies give way (if any)."""
    if breakaway is None:
        return watchdog

    def monitor(root_context):
        breakaway.give_way(root_context)
        return watchdog(root_context)

    return monitor


def simulate(scenario: Scenario, *, meshcat=None, parts: Parts = DEFAULT_PARTS):
    """Build and run `scenario` for its duration; returns a `Run` of the logged signals (`parts`:
    as `build_diagram`)."""
    return run_built(scenario, *build_diagram(scenario, meshcat, parts=parts))


def add_trajectory_source(
    *, builder: DiagramBuilder, scenario: Scenario, arm: Arm, q0, independent, X_ref
) -> AnchoredTrajectorySource:
    """The scenario's trajectory source, named "kernel_source": the kernel source of the paper (with
    the force-aware law, `kernel.law: force_aware`, whose `wrench_sensor` input `connect_force_aware`
    connects), the pseudo-inverse baseline, or with a drilling section the feed source of either."""
    k = scenario.kernel
    hold = dict(min_singular_value=k.min_singular_value, limit_margin_rad=k.limit_margin_rad)
    if k.law in ("force_aware", "planned") and arm.sensor_joint is None:
        raise ScenarioError(f"kernel.law: {k.law} reads the force sensor, and "
                            f"{arm.model_path.name} has no 'ft_sensor' weld (see arm.sensor_between)")  # fmt: skip
    if k.law == "force_aware":
        law, kind = (
            ForceAwareKernelLaw(arm, independent, k.rate_rad_per_s, k.force_aware, **hold),
            ForceAwareTrajectorySource,
        )
    elif k.law == "planned":
        if scenario.drilling.enabled or k.method == "pseudoinverse":
            raise ScenarioError("kernel.law: planned is a kernel law without the drill's feed (no drilling section)")
        point_m = scenario.pushes[0].point_m if scenario.pushes else PushConfig().point_m
        terms = manifold_terms(arm, q0, independent, point_m, k.planned.step_rad, k.planned.max_steps,
                               margin_rad=k.limit_margin_rad + capacity.MARGIN_RAD)  # fmt: skip
        law, kind = (
            PlannedKernelLaw(arm, independent, k.rate_rad_per_s, k.planned, terms, q0, **hold),
            PlannedTrajectorySource,
        )
    else:  # a Cartesian controller of the force task holds the posture: its law has no rate
        rate = k.rate_rad_per_s if scenario.task.method == "kernel" else 0.0 * np.asarray(k.rate_rad_per_s, float)
        law, kind = LinearKernelLaw(arm, independent, rate, **hold), KernelTrajectorySource
    try:
        if scenario.task.enabled:  # the force task's loop drives the feed (kernel_drake.systems.force_task)
            task_kind = ForceAwareTaskSource if k.law == "force_aware" else ForceTaskFeedSource
            system = task_kind(law, q0=q0, X_ref=X_ref, task=scenario.task, period_s=k.period_s,
                               anchor=k.anchor, integration=k.integration)  # fmt: skip
        elif scenario.drilling.enabled:  # the drill's feed along the tool axis (kernel_drake.systems.feed_source)
            system = make_feed_source(scenario, law, q0=q0, X_ref=X_ref)
        elif k.method == "pseudoinverse":
            system = PseudoInverseNullSpaceSource(
                law,
                q0=q0,
                X_ref=X_ref,
                period_s=scenario.servo.period_s,
                task_gain_per_s=k.task_gain_per_s,
                feedback=k.feedback,
            )
        else:
            system = kind(
                law, q0=q0, X_ref=X_ref, period_s=k.period_s, anchor=k.anchor,
                manifold_iterations=k.manifold_iterations, integration=k.integration,
                pose_feedback_gain_per_s=k.pose_feedback_gain_per_s,
            )  # fmt: skip
    except SingularConfigurationError as error:
        raise ScenarioError(f"arm.q0_rad: {error}") from None
    return builder.AddNamedSystem("kernel_source", system)


_MANIFOLDS: dict = {}  # manifold terms by (model, tool, q0, independent, point, step, steps): one per process


def manifold_terms(arm: Arm, q0, independent, point_m, step_rad: float, max_steps: int, *,
                   margin_rad: float = capacity.MARGIN_RAD) -> reach.ManifoldTerms:  # fmt: skip
    """The sampled self-motion through q0 and its push terms (`kernel_drake.kinematics.reach`), kept
    per process: a worker running many trials of one scenario samples its manifold once. The
    planned law samples `margin_rad` short of the joint limits: beyond its own stop margin
    (`kernel.limit_margin_rad`), so a path's last sample is not where its segments stop."""
    key = (str(arm.model_path), arm.tool_frame.name(), tuple(map(float, q0)), tuple(independent),
           tuple(map(float, point_m)), float(step_rad), int(max_steps), float(margin_rad),
           tuple(map(float, arm.effort_limit_Nm)))  # fmt: skip
    if key not in _MANIFOLDS:
        if len(_MANIFOLDS) > 16:
            _MANIFOLDS.clear()
        motion = capacity.self_motion_postures(arm, q0, independent, step_rad=step_rad, max_steps=max_steps,
                                               margin_rad=margin_rad)  # fmt: skip
        _MANIFOLDS[key] = reach.ManifoldTerms.of(arm, motion, point_m)
    return _MANIFOLDS[key]


def connect_force_aware(*, builder: DiagramBuilder, source_system, wrench: OutputPort) -> None:
    """The sensor's wrench to the force-aware or planned source (no such input for the linear law)."""
    if source_system.HasInputPort("wrench_sensor"):  # ForceAware*Source, PlannedTrajectorySource
        builder.Connect(wrench, source_system.GetInputPort("wrench_sensor"))
