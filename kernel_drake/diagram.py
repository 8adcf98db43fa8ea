"""The paper's control scheme as a Drake diagram, built from a `Scenario`.

    KernelTrajectorySource --x_desired, a_desired--> ServoWithCorrections --tau--> MultibodyPlant
       ^ q_measured (online anchors)                  ^ x_measured   ^ wrench_sensor   |    ^ pushes
       '---------------------- plant state ------------'              |                 |    '-- PushSource
    plant reaction forces, state --> ForceSensorModel ------------'                 |
    plant state / x_desired --> OrientationErrorMonitor (measured / theoretical) --> loggers

`build_diagram(scenario)` returns the diagram and `Handles` to its named systems and loggers;
`simulate(scenario)` runs it and returns a `kernel_drake.results.Run` of the logged signals.
"""

import time
from dataclasses import dataclass, field

import numpy as np
from pydrake.common import RandomDistribution, RandomGenerator
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import Diagram, DiagramBuilder, EventStatus
from pydrake.systems.primitives import ConstantVectorSource, Demultiplexer, LogVectorOutput, RandomSource

from kernel_drake.arm import ArmModelError, add_arm
from kernel_drake.baselines import PseudoInverseNullSpaceSource
from kernel_drake.force_sensor import ForceSensorModel
from kernel_drake.kernel_source import KernelTrajectorySource
from kernel_drake.monitor import OrientationErrorMonitor
from kernel_drake.pushes import PushSource
from kernel_drake.scenario import Scenario, ScenarioError
from kernel_drake.sensibility import SingularConfigurationError, sensibility
from kernel_drake.servo import ServoGains, ServoWithCorrections


@dataclass
class Handles:
    """Named parts of a built diagram."""

    arm: object
    source: KernelTrajectorySource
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


def _check_against_arm(scenario: Scenario, arm, source: str):
    """Fields that need the model: sizes, joint names, limits, a non-singular start."""
    n = arm.n
    q0 = np.asarray(scenario.arm.q0_rad, float)
    if q0.size != n:
        raise ScenarioError(f"{source}: arm.q0_rad: expected {n} joint angles for {arm.model_path.name}, got {q0.size}")
    lo, hi = arm.q_lower_rad, arm.q_upper_rad
    outside = np.flatnonzero((q0 < lo) | (q0 > hi))
    if outside.size:
        j = outside[0]
        raise ScenarioError(f"{source}: arm.q0_rad[{j}]: {q0[j]:.4g} rad is outside the limits "
                            f"[{lo[j]:.4g}, {hi[j]:.4g}] of {arm.joint_names[j]}")
    independent = []
    for name in scenario.kernel.independent_joints:
        if name not in arm.joint_names:
            raise ScenarioError(f"{source}: kernel.independent_joints: no joint {name!r} in "
                                f"{arm.model_path.name} (joints: {', '.join(arm.joint_names)})")
        independent.append(arm.joint_names.index(name))
    if len(independent) != n - 6:
        raise ScenarioError(f"{source}: kernel.independent_joints: a {n}-joint arm has {n - 6} independent "
                            f"kernel parameter(s), {len(independent)} named")
    s = sensibility(arm, q0)
    if s.is_singular:
        raise ScenarioError(f"{source}: arm.q0_rad: singular start configuration (kernel dimension "
                            f"{s.dim_sf0}, smallest singular value of the Jacobian {s.sigma_min:.2e})")
    return q0, independent


def build_diagram(scenario: Scenario, meshcat=None, *, source: str = "<scenario>"):
    """Build the diagram of `scenario`; returns (diagram, Handles).

    Raises ScenarioError (one line: source, field, reason) for what only the model can check.
    """
    builder = DiagramBuilder()
    try:
        arm = add_arm(builder=builder, model_path=scenario.arm.model or None,
                      tool_frame=scenario.arm.tool_frame, base_frame=scenario.arm.base_frame or None)
    except ArmModelError as error:
        raise ScenarioError(f"{source}: arm.model: {error}") from None
    plant = arm.plant
    n = arm.n
    q0, independent = _check_against_arm(scenario, arm, source)
    X_ref = arm.tool_pose(q0)

    k = scenario.kernel
    try:
        if k.method == "pseudoinverse":
            kernel = PseudoInverseNullSpaceSource(
                arm, q0=q0, independent=independent, rate_rad_per_s=k.rate_rad_per_s,
                period_s=scenario.servo.period_s, task_gain_per_s=k.task_gain_per_s, feedback=k.feedback,
                X_ref=X_ref, min_singular_value=k.min_singular_value)
        else:
            kernel = KernelTrajectorySource(
                arm, q0=q0, independent=independent, rate_rad_per_s=k.rate_rad_per_s, period_s=k.period_s,
                anchor=k.anchor, min_singular_value=k.min_singular_value, limit_margin_rad=k.limit_margin_rad,
                manifold_iterations=k.manifold_iterations, X_ref=X_ref, integration=k.integration,
                pose_feedback_gain_per_s=k.pose_feedback_gain_per_s)
    except SingularConfigurationError as error:
        raise ScenarioError(f"{source}: arm.q0_rad: {error}") from None
    kernel.set_name("kernel_source")
    builder.AddSystem(kernel)

    v = scenario.servo
    gains = ServoGains.from_rule(arm, q0, bandwidth_rad_per_s=v.bandwidth_rad_per_s, damping_ratio=v.damping_ratio,
                                 correction_gain=v.correction_gain, m1_per_s2=v.m1_per_s2, m2_per_s=v.m2_per_s, m3=v.m3)
    servo = builder.AddNamedSystem("servo", ServoWithCorrections(
        arm, gains, period_s=v.period_s, gravity_compensation=v.gravity_compensation,
        force_feedforward=v.force_feedforward, null_space_stiffness_ratio=v.null_space_stiffness_ratio,
        independent=independent))

    state = plant.get_state_output_port()
    builder.Connect(state, servo.GetInputPort("x_measured"))
    builder.Connect(kernel.GetOutputPort("x_desired"), servo.GetInputPort("x_desired"))
    builder.Connect(kernel.GetOutputPort("a_desired"), servo.GetInputPort("a_desired"))
    builder.Connect(servo.GetOutputPort("tau"), plant.get_actuation_input_port())
    split = builder.AddNamedSystem("state_split", Demultiplexer([n, n]))
    builder.Connect(state, split.get_input_port())
    builder.Connect(split.get_output_port(0), kernel.GetInputPort("q_measured"))

    c = scenario.sensor
    sensor = None
    if arm.sensor_joint is not None:
        sensor = builder.AddNamedSystem("force_sensor", ForceSensorModel(
            arm, period_s=c.period_s, cutoff_hz=c.cutoff_hz, tare=c.tare, bias=c.bias,
            noise_std=c.noise_std, range_=c.range, fault=c.fault, fault_window_s=c.fault_window_s))
        builder.Connect(plant.get_reaction_forces_output_port(), sensor.GetInputPort("reaction_forces"))
        builder.Connect(state, sensor.GetInputPort("x_measured"))
        if c.noise_std:
            noise = builder.AddNamedSystem("force_sensor.noise", RandomSource(
                RandomDistribution.kGaussian, 6, sampling_interval_sec=c.period_s))
            builder.Connect(noise.get_output_port(), sensor.GetInputPort("noise"))
        wrench = sensor.GetOutputPort("wrench_sensor")
    else:
        if v.force_feedforward != "none":
            raise ScenarioError(f"{source}: servo.force_feedforward: {arm.model_path.name} has no 'ft_sensor' weld")
        wrench = builder.AddNamedSystem("no_sensor", ConstantVectorSource(np.zeros(6))).get_output_port()
    builder.Connect(wrench, servo.GetInputPort("wrench_sensor"))

    if scenario.pushes:
        push = builder.AddNamedSystem("pushes", PushSource(arm, scenario.pushes))
        builder.Connect(push.GetOutputPort("spatial_forces"), plant.get_applied_spatial_force_input_port())
        push_W = push.GetOutputPort("force_W")
    else:  # nothing to apply: no Python call at every derivative evaluation
        push = None
        push_W = builder.AddNamedSystem("no_push", ConstantVectorSource(np.zeros(3))).get_output_port()

    monitors = {}
    for name, port in (("measured", state), ("theoretical", kernel.GetOutputPort("x_desired"))):
        monitor = builder.AddNamedSystem(f"monitor.{name}", OrientationErrorMonitor(arm, X_ref))
        builder.Connect(port, monitor.get_input_port())
        monitors[name] = monitor

    period = scenario.log_period_s
    logged = {
        "x": state,
        "x_desired": kernel.GetOutputPort("x_desired"),
        "anchor": kernel.GetOutputPort("anchor"),
        "kernel_direction": kernel.GetOutputPort("kernel_direction"),
        "tau": servo.GetOutputPort("tau"),
        "z": servo.GetOutputPort("z"),
        "saturated": servo.GetOutputPort("saturated"),
        "wrench_sensor": wrench,
        "push_W": push_W,
    }
    for name, monitor in monitors.items():
        logged[f"{name}.pose_error"] = monitor.GetOutputPort("pose_error")
    loggers = {}
    for name, port in logged.items():
        logger = LogVectorOutput(port, builder, publish_period=period)
        logger.set_name(f"log.{name}")
        loggers[name] = logger

    if meshcat is not None:
        from kernel_drake.recording import add_visualization

        extra = add_visualization(builder=builder, arm=arm, meshcat=meshcat, push_W=push_W, X_ref=X_ref,
                                  scenario=scenario)
    else:
        extra = {}

    diagram = builder.Build()
    diagram.set_name("kernel_drake")
    return diagram, Handles(arm, kernel, servo, sensor, push, monitors, loggers, gains, X_ref, q0, extra)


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


# A state entry (rad, rad/s) beyond this, or a non-finite one, means the simulation blew up.
BLOW_UP_LIMIT = 1e3


def _watchdog(diagram, handles, stop: dict):
    """Simulator monitor: stop (keeping the logs) at a non-finite or exploding state."""
    plant = handles.plant

    def monitor(root_context):
        x = root_context.get_continuous_state_vector().CopyToVector()
        if np.isfinite(x).all() and np.abs(x).max() < BLOW_UP_LIMIT:
            return EventStatus.Succeeded()
        v = plant.GetVelocities(plant.GetMyContextFromRoot(root_context))
        what = ("a non-finite state" if not np.isfinite(x).all() else
                f"a state entry of {np.abs(x).max():.3g} (joint rates up to {np.abs(v).max():.3g} rad/s)")
        stop["at_s"] = root_context.get_time()
        stop["reason"] = (f"the simulation blew up at t = {stop['at_s']:.4g} s ({what}): the closed loop is "
                          "unstable for these gains, pushes and integrator step")
        return EventStatus.ReachedTermination(diagram, stop["reason"])

    return monitor


def run_built(scenario: Scenario, diagram: Diagram, handles: Handles):
    """Run a built diagram for the scenario's duration; returns a `Run` of the logged signals.

    A blow-up (non-finite or exploding state) or a failure inside Drake stops the run early;
    the Run keeps the logs up to that moment and says why in `stats["stopped_early"]`.
    """
    from kernel_drake.results import Run

    simulator = make_simulator(scenario, diagram, handles)
    stop = {}
    simulator.set_monitor(_watchdog(diagram, handles, stop))
    start = time.perf_counter()
    try:
        simulator.Initialize()
        simulator.AdvanceTo(scenario.duration_s)
    except RuntimeError as error:
        stop["at_s"] = simulator.get_context().get_time()
        first = (str(error).strip().splitlines() or ["unknown error"])[0]
        stop["reason"] = f"the simulation failed at t = {stop['at_s']:.4g} s: {first}"
    stats = {"simulation_wall_time_s": time.perf_counter() - start, "stopped_early": stop or None}
    return Run.from_simulation(scenario, diagram, handles, simulator, stats=stats)


def simulate(scenario: Scenario, *, meshcat=None, source: str = "<scenario>"):
    """Build and run `scenario` for its duration; returns a `Run` of the logged signals."""
    return run_built(scenario, *build_diagram(scenario, meshcat, source=source))
