"""Realistic hardware (`hardware:`): each imperfection's physics in a real diagram, and its validation."""

import numpy as np
import pytest
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator, SimulatorConfig
from pydrake.systems.framework import DiagramBuilder, EventStatus
from pydrake.systems.primitives import ConstantVectorSource, ZeroOrderHold

from benchmarks import hardware as hardware_benchmark
from kernel_drake.robot.arm import PAPER_START_Q_RAD, add_arm, load_arm
from kernel_drake.sim.builder import build_diagram, make_simulator, simulate
from kernel_drake.sim.scenario import ArmConfig, ScenarioError, loads_scenario
from kernel_drake.systems.hardware.actuators import DriveDynamics
from kernel_drake.systems.hardware.friction import JointFriction, compiled, smoothing_for
from kernel_drake.systems.hardware.model_error import model_arm, moving_links
from kernel_drake.systems.hardware.profile import explicit

Q0 = np.asarray(PAPER_START_Q_RAD)
# The arm held still (no kernel motion, no push): what a model error alone does.
STILL = "duration_s: {duration}\nkernel: {{rate_rad_per_s: [0.0]}}\n"
PUSH = """duration_s: 0.6
kernel: {period_s: 1.0, anchor: planned}
pushes: [{direction: frontal, peak_N: 10.0, start_s: 0.05, rise_s: 0.2, hold_s: 0.2, fall_s: 0.1}]
"""


def _step_recorder(simulator, ports, context_of):
    """Records (t, value of each port) at the end of every integrator step."""
    rows = []

    def monitor(root):
        rows.append((root.get_time(), *[port.Eval(context_of(port, root)).copy() for port in ports]))
        return EventStatus.Succeeded()

    simulator.set_monitor(monitor)
    return rows


def _friction_run(torque_Nm: float, duration_s: float = 1.0):
    """The arm at q0 with its weight compensated (constant −g(q0)), friction in every joint and
    `torque_Nm` more on joint 7; returns (q7 travel rad, q̇7 at the end rad/s, the friction system)."""
    builder = DiagramBuilder()
    arm = add_arm(builder=builder)
    plant = arm.plant
    plant.SetPositions(arm.context, Q0)
    M = plant.CalcMassMatrix(arm.context)
    effort = arm.effort_limit_Nm
    coulomb, stribeck = 0.04 * effort, 0.01 * effort
    model = JointFriction(
        coulomb_Nm=coulomb, stribeck_Nm=stribeck, stribeck_velocity_rad_per_s=0.05, viscous_Nm_s_per_rad=[],
        smoothing_rad_per_s=smoothing_for(coulomb + stribeck, M, 0.001))  # fmt: skip
    friction = builder.AddSystem(compiled(model))  # as the diagram has it
    builder.Connect(plant.get_state_output_port(), friction.get_input_port())
    builder.Connect(friction.get_output_port(), plant.get_applied_generalized_force_input_port())
    tau = -plant.CalcGravityGeneralizedForces(arm.context)
    tau[6] += torque_Nm
    builder.Connect(builder.AddSystem(ConstantVectorSource(tau)).get_output_port(), plant.get_actuation_input_port())
    diagram = builder.Build()
    simulator = Simulator(diagram)
    ApplySimulatorConfig(SimulatorConfig(integration_scheme="runge_kutta2", max_step_size=0.001,
                                         use_error_control=False), simulator)  # fmt: skip
    context = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    plant.SetPositions(context, Q0)
    simulator.AdvanceTo(duration_s)
    return plant.GetPositions(context)[6] - Q0[6], plant.GetVelocities(context)[6], model, coulomb[6] + stribeck[6]


def test_friction_holds_a_joint_below_breakaway_and_lets_it_go_above():
    # Joint 7 carries 0.2 N·m of breakaway friction (4 % + 1 % of its 5 N·m): half of it creeps at
    # the tanh's regularised rate, 1.5 times it accelerates the joint away.
    travel_below, v_below, friction, breakaway = _friction_run(0.5 * 0.2)
    travel_above, _, _, _ = _friction_run(1.5 * 0.2)
    assert breakaway == pytest.approx(0.25)
    assert abs(travel_below) < 0.02, f"below breakaway joint 7 moved {travel_below:.4f} rad in 1 s"
    assert travel_above > 0.3, f"above breakaway joint 7 moved only {travel_above:.4f} rad in 1 s"
    # The creep is the regularised law's equilibrium: τ = F(v)·tanh(v/ε) + b·v with b the model's 0.2.
    tau = 0.1
    assert -friction.torque(np.r_[np.zeros(6), v_below])[6] + 0.2 * v_below == pytest.approx(tau, rel=0.05)


@pytest.mark.parametrize("viscous", [[], [0.3, 0.0, 1.0]])
def test_the_compiled_friction_is_the_python_law(viscous):
    model = JointFriction(coulomb_Nm=[2.0, 0.5, 0.0], stribeck_Nm=[1.0, 0.0, 0.0], stribeck_velocity_rad_per_s=0.05,
                          viscous_Nm_s_per_rad=viscous, smoothing_rad_per_s=[1e-3, 2e-3, 1e-3])  # fmt: skip
    system = compiled(model)
    context = system.CreateDefaultContext()
    for v in np.linspace(-0.3, 0.3, 61):
        x = np.r_[np.zeros(3), v, -0.5 * v, 2.0 * v]
        system.get_input_port().FixValue(context, x)
        expected = model.torque(x[3:])
        np.testing.assert_allclose(system.get_output_port().Eval(context), expected, rtol=1e-14, atol=1e-14,
                                   err_msg=f"v = {v}")  # fmt: skip
    assert np.abs(expected).max() > 2.0, "the law should reach its Coulomb level"


def _scenario(text: str, overrides=()):
    return loads_scenario(text, overrides=list(overrides))


def _sensor_run(latency: int):
    scenario = _scenario(PUSH, [f"hardware.sensor.latency_samples={latency}"])
    diagram, handles = build_diagram(scenario)
    simulator = make_simulator(scenario, diagram, handles)
    ports = [handles.sensor.GetOutputPort("wrench_sensor"), handles.servo.GetInputPort("wrench_sensor")]

    def context_of(port, root):
        return port.get_system().GetMyContextFromRoot(root)

    rows = _step_recorder(simulator, ports, context_of)
    simulator.AdvanceTo(scenario.duration_s)
    return np.array([r[1] for r in rows]), np.array([r[2] for r in rows])


def test_sensor_latency_delays_the_reading_by_exactly_k_samples():
    model, servo_in = _sensor_run(3)
    assert np.abs(model).max() > 5.0, "the push should load the sensor"
    np.testing.assert_array_equal(servo_in[3:], model[:-3], err_msg="the servo's reading is not 3 samples old")
    model0, servo0 = _sensor_run(0)
    np.testing.assert_array_equal(servo0, model0, err_msg="latency 0 must pass the reading through")


def test_a_link_mass_error_leaves_the_static_error_gravity_compensation_predicts():
    # The servo believes link4 (forearm, 2.5 kg) 20 % heavier; the corrections are off, so the static
    # stiffness is Ī·K1 per joint and Δq = (g_true − g_model)/(Ī·K1) at rest (Ī of the model).
    text = (
        STILL.format(duration=1.5)
        + "servo: {correction_gain: 0.0}\nhardware: {model_error: {mass_error: {link4: 0.2}}}\n"
    )
    scenario = _scenario(text)
    run = simulate(scenario)
    _, handles = build_diagram(scenario)
    model, arm = handles.hardware.model, handles.arm
    q = run.q_rad[-1]
    arm.plant.SetPositions(arm.context, q)
    model.plant.SetPositions(model.context, q)
    gap = model.plant.CalcGravityGeneralizedForces(model.context) - arm.plant.CalcGravityGeneralizedForces(arm.context)
    predicted = -gap / (handles.gains.inertia * handles.gains.K1)
    dq = q - Q0
    assert np.abs(predicted).max() > 1e-3, predicted
    np.testing.assert_allclose(dq, predicted, atol=2e-3 * np.abs(predicted).max(), rtol=0.02)
    assert np.abs(run.v_rad_per_s[-1]).max() < 1e-4, "not at rest yet"


def test_the_drawn_model_errors_stay_physical_and_within_bounds():
    arm = load_arm()
    for seed in range(5):
        config = explicit(_scenario("hardware: {profile: realistic, only: [model_error]}").hardware, arm)
        model, errors = model_arm(ArmConfig(), config.model_error, seed)
        for body in moving_links(model):
            M = body.CalcSpatialInertiaInBodyFrame(model.context)
            assert M.IsPhysicallyValid()
            mass_error, offset, inertia_error = errors[body.name()]
            assert M.get_mass() == pytest.approx(body.default_mass() * (1 + mass_error))
            assert abs(mass_error) <= 0.1 and np.linalg.norm(offset) <= 0.005 and abs(inertia_error) <= 0.2


def test_encoders_give_quantised_angles_and_velocities_from_their_differences():
    counts = 2**12  # coarse, so that the kernel motion crosses many counts per sample
    scenario = _scenario(STILL.format(duration=0.2).replace("[0.0]", "[0.25876]"),
                         [f"hardware.encoders.counts_per_revolution=[{', '.join([str(counts)] * 7)}]"])  # fmt: skip
    diagram, handles = build_diagram(scenario)
    simulator = make_simulator(scenario, diagram, handles)
    encoders = handles.hardware.systems["encoders"]
    ports = [handles.plant.get_state_output_port(), encoders.get_output_port()]

    def context_of(port, root):
        return port.get_system().GetMyContextFromRoot(root)

    rows = _step_recorder(simulator, ports, context_of)
    simulator.AdvanceTo(scenario.duration_s)
    x, measured = np.array([r[1] for r in rows]), np.array([r[2] for r in rows])
    step = 2 * np.pi / counts
    q_counts = np.round(x[:, :7] / step) * step
    np.testing.assert_allclose(measured[:, :7], q_counts, atol=1e-12)
    np.testing.assert_allclose(measured[1:, 7:], np.diff(q_counts, axis=0) / 0.001, atol=1e-9)
    assert np.abs(measured[:, 7:]).max() > 0.1, "the kernel motion should show in the velocities"


def _drive_response(delay_samples: int, time_constant_s: float, t_s):
    builder = DiagramBuilder()
    drive = builder.AddSystem(DriveDynamics(n=1, period_s=0.001, delay_samples=delay_samples,
                                            time_constant_s=time_constant_s))  # fmt: skip
    # A unit step from t = 0, held like the servo's torque (its sample at t_i is seen from t_i on).
    hold = builder.AddSystem(ZeroOrderHold(0.001, 1))
    builder.Connect(builder.AddSystem(ConstantVectorSource([1.0])).get_output_port(), hold.get_input_port())
    builder.Connect(hold.get_output_port(), drive.get_input_port())
    simulator = Simulator(builder.Build())
    out = []
    for t in t_s:
        simulator.AdvanceTo(t)
        out.append(drive.get_output_port().Eval(drive.GetMyContextFromRoot(simulator.get_context()))[0])
    return np.array(out)


def test_drive_lag_has_its_time_constant_and_the_delay_its_samples():
    t = np.array([0.0005, 0.001, 0.0025, 0.003, 0.006, 0.0125])
    np.testing.assert_allclose(_drive_response(0, 0.003, t), 1 - np.exp(-t / 0.003), rtol=1e-9)
    # Delayed by 2 samples, the drive applies over each period the mean of the exact lag curve.
    mid = np.arange(0.0005, 0.015, 0.001)
    delayed = _drive_response(2, 0.003, mid)
    np.testing.assert_array_equal(delayed[mid < 0.002], 0.0)
    late = mid >= 0.002
    start = np.floor(mid[late] * 1000) / 1000 - 0.002  # the period's start, from the step's arrival
    mean = 1 - 3.0 * (np.exp(-start / 0.003) - np.exp(-(start + 0.001) / 0.003))
    np.testing.assert_allclose(delayed[late], mean, rtol=1e-9)


def test_the_ideal_section_adds_nothing_and_the_profile_adds_every_part():
    ideal, _ = build_diagram(_scenario(PUSH))
    real, handles = build_diagram(_scenario(PUSH, ["hardware.profile=realistic", "hardware.seed=7"]))
    names = {s.get_name() for s in real.GetSystems()} - {s.get_name() for s in ideal.GetSystems()}
    # The delayed drives and the late sensor are one diagram of Drake systems (SampledHardware, C++).
    assert names == {"hardware.encoders", "hardware.encoders.join", "hardware.encoders.hold", "hardware.friction",
                     "hardware.sampled", "hardware.sensor.noise"}, names  # fmt: skip
    assert handles.hardware.model is not handles.arm and handles.hardware.config.model_error.payload_kg > 0


def test_a_short_realistic_run_holds_the_pose():
    run = simulate(_scenario(PUSH, ["hardware.profile=realistic", "hardware.seed=1", "random_seed=1"]))
    summary = run.summary()
    assert summary["stats"]["stopped_early"] is None
    assert 0 < summary["deviation"]["orientation_rad"]["max"] < 0.05


@pytest.mark.parametrize(
    ("override", "field"),
    [
        ("hardware.profile=fancy", "hardware.profile"),
        ("hardware.seed=-1", "hardware.seed"),
        ("hardware.only=[friction]", "hardware.only"),
        ("hardware.scale=2.0", "hardware.scale"),
        ("hardware.scale=0.0", "hardware.scale"),
        ("hardware.model_error.mass_error_bound=2.0", "hardware.model_error.mass_error_bound"),
        ("hardware.model_error.payload_kg=-1.0", "hardware.model_error.payload_kg"),
        ("hardware.model_error.payload_point_m=[0.0, 1.0]", "hardware.model_error.payload_point_m"),
        ("hardware.friction.coulomb_Nm=[1.0, -1.0]", "hardware.friction.coulomb_Nm"),
        ("hardware.friction.stribeck_velocity_rad_per_s=0.0", "hardware.friction.stribeck_velocity_rad_per_s"),
        ("hardware.sensor.latency_samples=1000", "hardware.sensor.latency_samples"),
        ("hardware.sensor.resolution=[0.1]", "hardware.sensor.resolution"),
        ("hardware.actuators.time_constant_s=5.0", "hardware.actuators.time_constant_s"),
        ("hardware.actuators.delay_samples=-1", "hardware.actuators.delay_samples"),
        ("hardware.encoders.counts_per_revolution=[2.5]", "hardware.encoders.counts_per_revolution"),
        ("hardware.model_error.mass_error={link4: nan}", "hardware.model_error.mass_error.link4"),
    ],
)
def test_hostile_hardware_fields_are_one_line_errors(override, field):
    with pytest.raises(ScenarioError) as error:
        _scenario(PUSH, [override])
    message = str(error.value)
    assert "\n" not in message and f": {field}" in message, message


@pytest.mark.parametrize(
    ("overrides", "field"),
    [
        (["hardware.friction.coulomb_Nm=[1.0, 1.0]"], "hardware.friction.coulomb_Nm"),
        (["hardware.model_error.mass_error={nolink: 0.1}"], "hardware.model_error.mass_error.nolink"),
        (
            [
                "hardware.friction.coulomb_Nm=[1, 1, 1, 1, 1, 1, 1]",
                "hardware.friction.smoothing_velocity_rad_per_s=1e-6",
            ],
            "hardware.friction.smoothing_velocity_rad_per_s",
        ),
        (["hardware.sensor.latency_samples=1", "servo.period_s=0.0"], "hardware.sensor"),
        (["hardware.profile=realistic", "hardware.friction.viscous_Nm_s_per_rad=[1.0]"], "hardware.friction"),
    ],
)
def test_hardware_fields_the_model_refuses_are_one_line_errors(overrides, field):
    with pytest.raises(ScenarioError) as error:
        build_diagram(_scenario(PUSH, overrides))
    message = str(error.value)
    assert "\n" not in message and f": {field}" in message, message


def test_without_a_cache_the_comparison_rows_are_unchanged_and_the_summary_says_so(tmp_path):
    from kernel_drake.experiments import hardware_prediction, paper

    assert hardware_prediction.load_cache(tmp_path / "none.json") is None
    rows = [{"experiment": "paper_push_left", "quantity": "q", "unit": "rad", "paper": 0.0045, "paper_text": "0.0045",
             "ours": 0.001, "ratio": 0.2, "kind": "predicted"}]  # fmt: skip
    assert hardware_prediction.attach([dict(r) for r in rows], None) == rows
    assert "No prediction cached" in hardware_prediction.markdown(rows, None)
    assert paper.REALISTIC_COLUMN not in paper.markdown_table(rows)


def test_the_shipped_prediction_is_of_the_current_profile():
    from kernel_drake.experiments import hardware_prediction

    prediction = hardware_prediction.load_cache()
    assert prediction is not None, "diagrams/predictions/hardware_realistic.json is missing"
    assert prediction["profile_sha256"] == hardware_prediction.profile_sha256(), "stale: rerun predict_hardware.py"
    assert prediction["draws"] >= 50
    for experiment in hardware_prediction.PUSH_EXPERIMENTS:
        assert prediction["experiments"][experiment]["draws_ok"] >= 50, experiment


@pytest.mark.parametrize(
    "hardware",
    [
        {"profile": "realistik"},
        {"friction": {"coulomb_Nm": [1.0, 2.0]}},
        {"sensor": {"latency_samples": 2.5}},
        {"model_error": {"payload_kg": "heavy"}},
        {"unknown": 1},
    ],
)
def test_the_cli_exits_2_with_one_line_for_a_bad_hardware_section(tmp_path, hardware):
    import contextlib
    import io

    import yaml

    from kernel_drake.apps import run_scenario

    path = tmp_path / "scenario.yaml"
    path.write_text(yaml.safe_dump({"duration_s": 0.02, "log_period_s": 0.01, "hardware": hardware}))
    stderr = io.StringIO()
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(stderr):
        code = run_scenario.main([str(path), "--out", str(tmp_path / "out")])
    lines = stderr.getvalue().strip().splitlines()
    assert code == 2 and len(lines) == 1 and "hardware" in lines[0] and str(path) in lines[0], stderr.getvalue()
    assert not (tmp_path / "out").exists()


def test_required_scale_interpolates_and_extrapolates_in_log_log():
    from kernel_drake.experiments.hardware_prediction import required_scale

    # A part whose median grows linearly with its magnitude (1×, 3×, 10×).
    assert required_scale([0.001, 0.003, 0.01], 0.005) == (pytest.approx(5.0), False)
    assert required_scale([0.001, 0.003, 0.01], 0.03) == (pytest.approx(30.0), True)
    assert required_scale([0.001, 0.001, 0.001], 0.03) == (None, False)


def test_the_benchmark_report_has_the_hardware_section():
    row = {"ideal_wall_s": 1.0, "realistic_wall_s": 1.6, "ideal_cpu_s": 0.4, "realistic_cpu_s": 0.58,
           "wall_ratio": 1.6, "ratio": 1.45}  # fmt: skip
    result = {"reps": 3, "experiments": {"paper_frontal_push": row}, "worst_ratio": 1.45, "goal_ratio": 1.5,
              "holds": True}  # fmt: skip
    text = hardware_benchmark.markdown_section(result)
    assert "## 10. Realistic hardware" in text and "| paper_frontal_push | 0.400 | 0.580 | 1.45× | 1.60× |" in text
    assert "1.45× against the goal ≤ 1.5×: met" in text and hardware_benchmark.markdown_section(None) == ""


def test_a_stribeck_hump_alone_is_friction_in_the_diagram():
    s = loads_scenario("hardware: {friction: {coulomb_Nm: [0, 0, 0, 0, 0, 0, 0], stribeck_Nm: [0.5, 0.5, 0.5, 0.2, 0.2, 0.1, 0.1]}}",
                       source="<stribeck>")  # fmt: skip
    assert not s.hardware.friction.is_ideal()
    _, handles = build_diagram(s)
    assert "friction" in handles.hardware.systems, "a breakaway torque without a Coulomb level is not left out"
