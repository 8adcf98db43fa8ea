"""What makes a run cheap keeps its results: diagram-level checks, no timing.

* the sampled servo's z is a C++ LinearSystem's state (the servo diagram's "corrections"), driven
  by the held forcing (the first half of the servo's one hold, [K·V, τ]): the servo has no other continuous state, and z obeys eq. (7) between samples;
* the monitors' pose errors come from the logs, bit for bit what their output ports give, and
  what `kernel_drake.kinematics.pose.pose_error` gives;
* the anchors log (sampled at the anchor updates) has every anchor of a fast re-anchoring run;
* the servo's and the log's x_desired, computed in C++ from the source's anchor, is the source's
  own Python port bit for bit, moving and stopped short of a joint limit;
* eq. (7) solved exactly per sample (`benchmarks.levers.EXACT_CORRECTIONS`, measured and not
  kept) is the servo's law: it moves the arm by less than 1e-6 rad;
* the sensor's samples read the plant's own context where `make_simulator` lets them: the same logs,
  bit for bit, as on the sensor's scratch context;
* the saturation flags come from the logged law before the saturation, after the run: 1 exactly
  where the logged torque is at its limit;
* the Python calls per simulated second of a push scenario stay below a bound (a regression
  guard on the structure: the 3 s frontal push measures 28,054).
"""

import cProfile
import pstats

import numpy as np
import pytest
from scipy.linalg import expm

from benchmarks import levers
from kernel_drake.experiments import paper
from kernel_drake.kinematics.kernel_law import Anchor
from kernel_drake.kinematics.pose import pose_error
from kernel_drake.sim.builder import build_diagram, make_simulator, run_built, simulate
from kernel_drake.sim.scenario import load_scenario
from kernel_drake.systems import pushes

from helpers import ROOT

MAX_CALLS_PER_SIM_S = 29_500  # measured 28,232 (this 0.6 s frontal push; 3 s scenario: 28,054); goal 30,000


def frontal_push(duration_s=0.6, **changes):
    scenario = load_scenario(paper.scenario_path("paper_frontal_push"))
    scenario.duration_s = duration_s
    scenario.pushes[0].start_s = 0.1  # rising from 0.1 s to 0.4 s, then held
    for name, value in changes.items():
        section, field = name.split("__")
        setattr(getattr(scenario, section), field, value)
    return scenario


@pytest.fixture(scope="module")
def built():
    scenario = frontal_push()
    diagram, handles = build_diagram(scenario)
    simulator = make_simulator(scenario, diagram, handles)
    simulator.Initialize()
    simulator.AdvanceTo(scenario.duration_s)
    return scenario, diagram, handles, simulator


def test_the_sampled_servo_has_z_in_a_cpp_integrator(built):
    _, _, handles, simulator = built
    servo = handles.servo
    corrections = servo.GetSubsystemByName("corrections")
    # z is the servo's only continuous state, that of its C++ LinearSystem.
    assert servo.num_continuous_states() == corrections.num_continuous_states() == 2 * handles.arm.n
    hold = servo.GetSubsystemByName("hold")  # the held [K·V, τ]: the corrections read K·V through their B
    # Between two samples z follows eq. (7) with the forcing held: ζ(t + T) = e^{A T} ζ(t) + ∫ e^{A s} ds · f.
    A = corrections.A()
    context = simulator.get_mutable_context()
    zeta0 = corrections.GetMyContextFromRoot(context).get_continuous_state_vector().CopyToVector()
    B = corrections.B()
    forcing = B @ hold.get_output_port().Eval(hold.GetMyContextFromRoot(context))
    T = 0.001
    t = context.get_time()
    simulator.AdvanceTo(t + T)
    zeta1 = corrections.GetMyContextFromRoot(simulator.get_context()).get_continuous_state_vector().CopyToVector()
    # The held forcing of [t, t + T) is the one the servo wrote at t (the sample at t happens in this step).
    forcing1 = B @ hold.get_output_port().Eval(hold.GetMyContextFromRoot(simulator.get_context()))
    size = A.shape[0]
    block = expm(np.block([[A, np.eye(size)], [np.zeros((size, 2 * size))]]) * T)
    exact = block[:size, :size] @ zeta0 + block[:size, size:] @ forcing1
    assert np.abs(forcing).max() > 0 and np.abs(zeta1 - zeta0).max() > 1e-9, "z moves under the push"
    # RK2 at 1 ms on this linear ODE: its local error is O((|A| T)³ |ζ|), far below the change of z.
    np.testing.assert_allclose(zeta1, exact, rtol=0, atol=1e-3 * np.abs(zeta1 - zeta0).max())


def test_the_monitors_pose_errors_from_the_logs_are_their_outputs(built):
    _, _, handles, simulator = built
    context = simulator.get_context()
    x = handles.plant.GetPositions(handles.plant.GetMyContextFromRoot(context))
    monitor = handles.monitors["measured"]
    port = monitor.GetOutputPort("pose_error").Eval(monitor.GetMyContextFromRoot(context))
    (row,) = monitor.pose_errors([context.get_time()], x[None, :])
    assert np.array_equal(row, port), "the same function, the same bits"
    error = pose_error(handles.X_ref, handles.arm.tool_frame.CalcPoseInWorld(monitor._context))
    assert row[0] == error.angle_rad and np.array_equal(row[1:5], error.euler_parameters)
    assert np.array_equal(row[5:], error.position_m)
    assert row[0] > 1e-4, "rad: the push turns the tool"


def test_the_anchors_log_has_every_anchor_of_a_fast_re_anchoring():
    run = simulate(frontal_push(duration_s=0.1, kernel__period_s=0.003, kernel__anchor="measured"))
    # Anchors at 0 and every 3 ms before the end (0.099 s is the last): 34, each at its own time.
    np.testing.assert_allclose(run.anchor_times_s, 0.003 * np.arange(34), rtol=0, atol=1e-12)


def test_x_desired_in_cpp_is_the_sources_port_bit_for_bit(built):
    _, diagram, handles, simulator = built
    context = simulator.get_mutable_context()
    source, cpp = handles.source, diagram.GetSubsystemByName("x_desired")
    source_context = source.GetMyMutableContextFromRoot(context)
    anchor = source.anchor(source_context)
    n, t0 = handles.arm.n, context.get_time()
    for t_stop in (np.inf, 0.05):  # moving, and a segment that stops 0.05 s after its anchor
        state = anchor.to_vector()
        state[2 * n + Anchor.T_STOP] = t_stop
        source_context.SetDiscreteState(0, state)  # the source's first discrete state is its anchor
        for dt in (0.0, 0.0123, 0.05, 0.2):
            context.SetTime(anchor.t_s + dt)
            python = source.GetOutputPort("x_desired").Eval(source_context)
            assert np.array_equal(cpp.get_output_port().Eval(cpp.GetMyContextFromRoot(context)), python)
        assert t_stop == np.inf or not python[n:].any(), "stopped: q̇_d = 0"
    context.SetTime(t0)


def _profiled_calls(simulator, duration_s) -> dict:
    """cProfile's counts of a run of `simulator` to `duration_s`: {(file, line, function): (calls, ...)}."""
    profile = cProfile.Profile()
    profile.enable()
    simulator.Initialize()
    simulator.AdvanceTo(duration_s)
    profile.disable()
    return pstats.Stats(profile).stats


def test_a_push_scenario_stays_within_its_python_call_budget(built):
    scenario, diagram, handles, _ = built
    stats = _profiled_calls(make_simulator(scenario, diagram, handles), scenario.duration_s)
    calls = sum(v[1] for v in stats.values()) / scenario.duration_s
    assert calls <= MAX_CALLS_PER_SIM_S, f"{calls:,.0f} Python calls per simulated second"


def test_the_exact_corrections_arrangement_is_the_same_law(built):
    # benchmark section 9: eq. (7) solved exactly per sample instead of integrated by RK2 moves
    # the arm by no more than RK2's own error on z (RK2 at 1 ms against RK5: 2.2e-7 rad in q).
    scenario, _, _, _ = built
    design = simulate(scenario)
    exact = simulate(scenario, parts=levers.EXACT_CORRECTIONS)
    assert exact.stats["stopped_early"] is None
    np.testing.assert_allclose(exact.tau_Nm[0], design.tau_Nm[0], rtol=1e-12, atol=1e-12)  # the law at t = 0
    assert 0 < np.abs(exact.q_rad - design.q_rad).max() < 1e-6
    assert np.abs(exact.z_rad - design.z_rad).max() < 1e-3 * np.abs(design.z_rad).max()


def test_the_held_push_arrangement_holds_each_samples_mean(built):
    # benchmark section 9: the push source of `held_pushes_parts`, its force over each sample the
    # push's exact mean there (the sample's impulse exact), for samples across the trapezoid's corners.
    scenario, _, _, _ = built
    T = scenario.servo.period_s
    _, handles = build_diagram(scenario, parts=levers.held_pushes_parts(T))
    assert isinstance(handles.push, levers.HeldPushSource)
    push = scenario.pushes[0]
    for t0 in (push.start_s - 0.4 * T, push.start_s + 0.3 * push.rise_s, push.start_s + push.rise_s - 0.4 * T):
        t = np.linspace(t0, t0 + T, 100_001)
        mean = np.trapezoid([pushes.push_magnitude_N(push, ti) for ti in t], t) / T
        assert levers.mean_magnitude_N(push, t0, t0 + T) == pytest.approx(mean, rel=1e-8), f"t0 = {t0} s"


def test_the_sensor_writing_the_feedforward_is_the_servos_own_law_bit_for_bit():
    # The sensor computes −J_Sᵀ F in its sample and the servo adds it after its hold (one Python
    # entry point per sample for both); any other servo factory keeps the servo's own model terms.
    import functools

    from kernel_drake.sim.builder import Parts
    from kernel_drake.systems.servo import ServoWithCorrections

    scenario = frontal_push(duration_s=0.3)
    merged, separate = (
        simulate(scenario),
        simulate(scenario, parts=Parts(servo=functools.partial(ServoWithCorrections))),
    )
    _, handles = build_diagram(scenario)
    assert [s.get_name() for s in handles.servo.python_parts()] == ["saturated"]
    assert handles.sensor.HasOutputPort("tau_feedforward")
    assert np.abs(merged.wrench_sensor).max() > 0.5, "the push is felt and fed forward"
    for key, value in merged.arrays().items():
        assert np.array_equal(value, separate.arrays()[key], equal_nan=value.dtype.kind == "f"), key


def _calls_to(simulator, duration_s, name: str) -> int:
    """How many times a run of `simulator` to `duration_s` calls the pybind function `name`."""
    return sum(v[1] for key, v in _profiled_calls(simulator, duration_s).items() if name in key[2])


def test_the_sensor_reading_the_plants_context_reads_what_its_scratch_context_would_bit_for_bit():
    # make_simulator lets the sensor's samples read the plant's own context (its kinematics at x);
    # a simulator made before it for the same diagram is no longer the one the sensor reads, and its
    # samples set the sensor's scratch context from x_measured: the same logs, bit for bit.
    scenario = frontal_push(duration_s=0.3)
    diagram, handles = build_diagram(scenario)
    scratch = make_simulator(scenario, diagram, handles)
    plant_read = make_simulator(scenario, diagram, handles)
    samples = round(scenario.duration_s / scenario.sensor.period_s)
    assert _calls_to(scratch, scenario.duration_s, "SetPositionsAndVelocities") >= samples
    assert _calls_to(plant_read, scenario.duration_s, "SetPositionsAndVelocities") == 0
    for name, logger in handles.loggers.items():
        a, b = logger.FindLog(scratch.get_context()).data(), logger.FindLog(plant_read.get_context()).data()
        assert a.size and np.array_equal(a, b), name
    assert np.abs(handles.loggers["wrench_sensor"].FindLog(plant_read.get_context()).data()).max() > 0.5


def test_the_sensor_feeds_forward_only_where_the_servo_would_read_its_reading_as_it_is():
    for changes in ({"servo__force_feedforward": "last_link"}, {"servo__null_space_stiffness_ratio": 0.5},
                    {"sensor__period_s": 0.002}, {"servo__period_s": 0.0}):  # fmt: skip
        scenario = frontal_push(duration_s=0.1, **changes)
        _, handles = build_diagram(scenario)
        assert not handles.sensor.HasOutputPort("tau_feedforward"), changes
        assert not handles.servo.HasInputPort("tau_feedforward"), changes


def test_the_saturation_flags_from_the_logged_law_are_where_the_torque_was_clipped():
    # A push the arm cannot hold (tests/sim/test_robustness.py); the flags come from the logged law
    # before the saturation after the run, with the servo's own function.
    scenario = load_scenario(ROOT / "diagrams" / "singular_push.yaml")
    scenario.duration_s = 1.0
    diagram, handles = build_diagram(scenario)
    assert not any(name == "saturated" for name in handles.loggers), "no Python call at the log samples"
    run = run_built(scenario, diagram, handles)
    effort = handles.servo.effort_limit_Nm
    assert run.saturated.any() and not run.saturated.all(), "some samples saturated, not all"
    # Saturation clips to ±effort exactly: the flags are 1 exactly where the logged torque is at its limit.
    assert np.array_equal(run.saturated.astype(bool), np.abs(run.tau_Nm) == effort)
