"""The simulation diagram: build the real diagram, simulate, assert physics."""

import copy

import numpy as np
import pytest
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import DiagramBuilder, InputPortSelection, OutputPortSelection
from pydrake.systems.primitives import ConstantVectorSource, Linearize

from kernel_drake.kinematics.pose import angle_between, error_vector_W, pose_error
from kernel_drake.kinematics.sensibility import jacobian
from kernel_drake.robot.arm import PAPER_START_Q_RAD, add_arm, load_arm
from kernel_drake.sim.builder import simulate
from kernel_drake.sim.scenario import loads_scenario
from kernel_drake.systems.monitor import OrientationErrorMonitor
from kernel_drake.systems.servo import ServoGains, ServoWithCorrections

from helpers import DIAGRAMS

Q0 = np.asarray(PAPER_START_Q_RAD)


@pytest.fixture(scope="module")
def arm():
    return load_arm()


def scenario(text="", **overrides):
    s = loads_scenario(text)
    for key, value in overrides.items():
        setattr(s, key, value)
    return s


@pytest.fixture(scope="module")
def runs_by_period():
    """The no-push kernel trajectory over 3 s with no re-anchoring, every 1 s and every 0.1 s."""
    return {period: simulate(scenario(f"kernel: {{period_s: {period}}}")) for period in (0.0, 1.0, 0.1)}


def test_every_anchor_starts_a_kernel_direction_and_their_number_is_duration_over_period(arm, runs_by_period):
    for period, run in runs_by_period.items():
        expected = 1 if period == 0 else round(3.0 / period)
        assert len(run.anchor_times) == expected, (period, run.anchor_times)
        if period:
            assert np.allclose(run.anchor_times, np.arange(expected) * period, atol=1e-9)
        # Just after every anchor, q̇_d lies in the kernel of J(q_anchor).
        for count in np.unique(run.anchor_count):
            i = np.flatnonzero(run.anchor_count == count)[0]
            q_a = run.anchor_q_rad[i]
            qdot = run.v_d_rad_per_s[i]
            assert np.linalg.norm(qdot) > 0.1
            assert np.linalg.norm(jacobian(arm, q_a) @ qdot) <= 1e-9, (period, count)
            # q7 follows the linear law at the calibrated rate.
            assert qdot[6] == pytest.approx(0.25876)


def test_theoretical_error_shrinks_as_the_period_shrinks(runs_by_period):
    final = {p: run.orientation_error_rad["theoretical"][-1] for p, run in runs_by_period.items()}
    assert final[0.0] == pytest.approx(0.1846, abs=2e-4), "the calibration point"
    assert final[0.0] > final[1.0] > final[0.1], final
    assert final[1.0] > 3.0 * final[0.1]


def test_planned_desired_configuration_is_continuous_across_anchors(runs_by_period):
    run = runs_by_period[1.0]
    steps = np.abs(np.diff(run.q_d_rad, axis=0)).max(axis=1)
    # One log period at the largest joint rate bounds every step, anchors included.
    bound = 1.01 * np.abs(run.v_d_rad_per_s).max() * np.diff(run.t_s).max()
    assert steps.max() <= bound


def test_servo_holds_a_still_desired_state_against_gravity():
    run = simulate(scenario("duration_s: 1.0\nkernel: {rate_rad_per_s: [0.0]}"))
    drift = np.abs(run.q_rad - Q0).max()
    assert drift <= 1e-6, f"drift {drift:.2e} rad over 1 s"
    assert np.abs(run.z_rad).max() <= 1e-9, "z stays 0 when the errors are 0"
    assert np.abs(run.tau_Nm[-1]).max() > 1.0, "it is holding the arm's weight"


def test_closed_loop_linearized_at_rest_is_stable(arm):
    builder = DiagramBuilder()
    sim_arm = add_arm(builder=builder)
    gains = ServoGains.from_rule(
        arm,
        Q0,
        bandwidth_rad_per_s=40.0,
        damping_ratio=1.0,
        correction_gain=-1.0,
        m1_per_s2=1600.0,
        m2_per_s=80.0,
        m3=0.0,
    )
    servo = builder.AddSystem(ServoWithCorrections(sim_arm, gains, period_s=0.0, force_feedforward="none"))
    builder.Connect(sim_arm.plant.get_state_output_port(), servo.GetInputPort("x_measured"))
    builder.Connect(servo.GetOutputPort("tau"), sim_arm.plant.get_actuation_input_port())
    # The desired state at rest, no desired acceleration, no measured push.
    for port, value in (
        ("x_desired", np.concatenate([Q0, np.zeros(7)])),
        ("a_desired", np.zeros(7)),
        ("wrench_sensor", np.zeros(6)),
    ):
        builder.Connect(builder.AddSystem(ConstantVectorSource(value)).get_output_port(), servo.GetInputPort(port))
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    sim_arm.plant.SetPositions(sim_arm.plant.GetMyMutableContextFromRoot(context), Q0)
    linear = Linearize(
        diagram,
        context,
        input_port_index=InputPortSelection.kNoInput,
        output_port_index=OutputPortSelection.kNoOutput,
        equilibrium_check_tolerance=1e-6,
    )
    eigenvalues = np.linalg.eigvals(linear.A())
    assert eigenvalues.size == 28  # 14 plant states + z, ż
    # The slowest mode is the corrections' s² + 2K2 s + 2K1 = 0 root, −23.4 1/s for an ideal
    # decoupled joint (K2 = 80, K1 = 1600); coupling and friction move it a little.
    assert eigenvalues.real.max() < -15.0, f"slowest mode {eigenvalues.real.max():.3f} 1/s"


def test_corrections_reduce_the_tracking_error_of_the_frontal_push():
    text = (DIAGRAMS / "paper_frontal_push.yaml").read_text()
    with_corrections = simulate(loads_scenario(text))
    without = loads_scenario(text)
    without.servo.correction_gain = 0.0
    without = simulate(without)
    rms_on = np.sqrt(np.mean(with_corrections.tracking_error_rad**2))
    rms_off = np.sqrt(np.mean(without.tracking_error_rad**2))
    assert np.abs(without.z_rad).max() == 0.0
    assert rms_on < 0.75 * rms_off, (rms_on, rms_off)


def constant_push_run(direction="below", feedforward="sensor_frame", peak=10.0):
    return simulate(
        scenario(f"""
duration_s: 1.5
kernel: {{rate_rad_per_s: [0.0]}}
servo: {{force_feedforward: {feedforward}}}
pushes: [{{direction: {direction}, peak_N: {peak}, start_s: 0.1, rise_s: 0.2, hold_s: 5.0, fall_s: 0.0}}]
""")
    )


def applied_wrench_in_sensor_frame(arm, q, f_W, point_L):
    """The push as a wrench about the sensor origin, in the sensor frame (torque, force)."""
    plant, context = arm.plant, arm.context
    plant.SetPositions(context, q)
    X_WS = arm.sensor_frame.CalcPoseInWorld(context)
    p_W = arm.last_body.body_frame().CalcPoseInWorld(context).multiply(point_L)
    R_SW = X_WS.rotation().inverse().matrix()
    return np.concatenate([R_SW @ np.cross(p_W - X_WS.translation(), f_W), R_SW @ f_W])


@pytest.mark.parametrize("direction", ["frontal", "below", "left"])
def test_sensor_reads_the_applied_wrench_in_its_frame(arm, direction):
    run = constant_push_run(direction)
    expected = applied_wrench_in_sensor_frame(arm, run.q_rad[-1], run.push_W_N[-1], np.array([0.1, 0.0, 0.0]))
    reading = run.wrench_sensor[-1]
    assert np.linalg.norm(reading[3:] - expected[3:]) <= 0.02 * np.linalg.norm(expected[3:])
    assert np.linalg.norm(reading[:3] - expected[:3]) <= 0.02 * np.linalg.norm(expected[:3])
    assert np.linalg.norm(run.push_W_N[-1]) == pytest.approx(10.0)


def test_sensor_reads_zero_without_a_push(runs_by_period):
    run = runs_by_period[0.0]
    # Only the inertial forces of the bodies beyond the sensor remain: at the start (and at
    # anchors), where the desired velocity steps, and tiny at constant kernel speed.
    steady = run.t_s > 0.1
    assert np.abs(run.wrench_sensor[steady, 3:]).max() < 0.01, "N, tared, while the arm moves along the kernel"
    assert np.abs(run.wrench_sensor[steady, :3]).max() < 0.002, "N·m"
    for run in runs_by_period.values():
        assert np.abs(run.wrench_sensor[:, 3:]).max() < 0.2, "N, including the velocity steps"


def test_force_feedforward_makes_the_tool_deviation_under_a_push_smaller(arm):
    deviation = {}
    for feedforward in ("none", "sensor_frame", "last_link"):
        run = constant_push_run("left", feedforward)
        deviation[feedforward] = np.linalg.norm(run.position_error_m["measured"][-1])
    assert deviation["sensor_frame"] < deviation["none"], deviation
    assert deviation["last_link"] < 0.2 * deviation["none"], deviation


def test_feedforward_sign_holds_the_push_with_minus_J_transpose_F(arm):
    run = constant_push_run("left", "last_link")
    # At rest under the push, the servo's PD part is ~0: τ ≈ g-compensation − Jᵀ F_W.
    q = run.q_rad[-1]
    plant, context = arm.plant, arm.context
    plant.SetPositions(context, q)
    W = plant.world_frame()
    J = plant.CalcJacobianSpatialVelocity(
        context, JacobianWrtVariable.kV, arm.last_body.body_frame(), np.array([0.1, 0.0, 0.0]), W, W
    )
    F_W = np.concatenate([np.zeros(3), run.push_W_N[-1]])
    expected = -plant.CalcGravityGeneralizedForces(context) - J.T @ F_W
    assert np.allclose(run.tau_Nm[-1], expected, atol=0.02 * np.abs(J.T @ F_W).max())


def test_monitor_is_zero_at_the_start_and_exact_for_a_known_rotation(arm):
    X_ref = arm.tool_pose(Q0)
    monitor = OrientationErrorMonitor(arm, X_ref)
    context = monitor.CreateDefaultContext()
    monitor.get_input_port().FixValue(context, np.concatenate([Q0, np.zeros(7)]))
    assert monitor.GetOutputPort("orientation_error").Eval(context)[0] == 0.0
    assert np.allclose(monitor.GetOutputPort("euler_parameters").Eval(context), [1, 0, 0, 0])
    # Turning joint 7 by δ turns the tool by exactly δ about joint 7's axis.
    for delta in (1e-3, 0.2, -0.5):
        q = Q0.copy()
        q[6] += delta
        monitor.get_input_port().FixValue(context, np.concatenate([q, np.zeros(7)]))
        assert monitor.GetOutputPort("orientation_error").Eval(context)[0] == pytest.approx(abs(delta), abs=1e-12)
        e = monitor.GetOutputPort("euler_parameters").Eval(context)
        assert np.linalg.norm(e) == pytest.approx(1.0)
        assert e[0] == pytest.approx(np.cos(delta / 2), abs=1e-12)
    X = RigidTransform(RollPitchYaw(0.1, -0.2, 0.3), [0.01, 0.02, -0.03])
    angle, e, dp, _ = pose_error(RigidTransform(), X)
    assert angle == pytest.approx(RotationMatrix(RollPitchYaw(0.1, -0.2, 0.3)).ToAngleAxis().angle(), abs=1e-12)
    assert np.allclose(dp, [0.01, 0.02, -0.03])


def test_pose_error_is_one_computation_accurate_at_small_angles():
    R_ref = RotationMatrix(RollPitchYaw(0.3, -0.4, 1.1))
    X_ref = RigidTransform(R_ref, [0.4, 0.1, 0.3])
    axis = np.array([0.2, -0.6, 0.77]) / np.linalg.norm([0.2, -0.6, 0.77])  # in the reference frame
    for angle in (1e-10, 1e-7, 1e-4, 0.3, 3.0):
        R = R_ref.multiply(RotationMatrix(AngleAxis(angle, axis)))
        error = pose_error(X_ref, RigidTransform(R, X_ref.translation()))
        # The angle is exact to the rounding of the rotation matrices it comes from (~1e-16 rad)
        # at every size; arccos of the quaternion's scalar part returns 0 below ~1e-8 rad.
        assert abs(error.angle_rad - angle) <= 1e-14, angle
        assert 2.0 * np.arccos(min(1.0, error.euler_parameters[0])) == 0.0 or angle > 1e-8
        # The rotation vector, in W, is R_ref·(angle·axis), the error J maps joint steps to.
        assert np.abs(error.rotation_W - R_ref.matrix() @ (angle * axis)).max() <= 1e-14
        assert np.allclose(error_vector_W(X_ref, RigidTransform(R, X_ref.translation()))[:3], error.rotation_W)
        # The angle between two orientations from their Euler parameters agrees.
        e_ref = np.array([1.0, 0.0, 0.0, 0.0])
        assert abs(angle_between(e_ref[None], error.euler_parameters[None])[0] - angle) <= 1e-14


def test_every_scenario_file_loads_and_runs_and_two_runs_are_identical():
    files = sorted(DIAGRAMS.glob("*.yaml"))
    assert len(files) >= 5
    for path in files:
        s = loads_scenario(path.read_text(), source=str(path))
        s.duration_s = 0.3
        a, b = simulate(s), simulate(copy.deepcopy(s))
        for key, value in a.arrays().items():
            assert np.array_equal(value, b.arrays()[key]), (path.name, key)
        assert np.isfinite(a.q_rad).all()


def test_continuous_and_sampled_servo_agree(arm):
    sampled = simulate(scenario("duration_s: 0.5\nsensor: {cutoff_hz: 0.0}"))
    continuous = simulate(scenario("duration_s: 0.5\nservo: {period_s: 0.0}"))
    assert np.abs(sampled.q_rad - continuous.q_rad).max() < 1e-3


def test_continuous_servo_computes_its_law_once_for_both_outputs(monkeypatch):
    from kernel_drake.sim.builder import build_diagram
    from kernel_drake.systems.servo import ServoModelTerms_

    calls = []
    terms = ServoModelTerms_[float]._calc_tau_model
    monkeypatch.setattr(ServoModelTerms_[float], "_calc_tau_model",
                        lambda self, context, output: calls.append(1) or terms(self, context, output))  # fmt: skip
    diagram, handles = build_diagram(scenario("servo: {period_s: 0.0}"))
    servo = handles.servo
    context = diagram.CreateDefaultContext()
    handles.plant.SetPositions(handles.plant.GetMyMutableContextFromRoot(context), handles.q0)
    servo_context = servo.GetMyMutableContextFromRoot(context)
    # z far from the error: the PD torque Ī·K1·z saturates some joints but not all.
    servo_context.SetContinuousState(np.concatenate([np.full(7, 0.1), np.zeros(7)]))
    tau = servo.GetOutputPort("tau").Eval(servo_context)
    saturated = servo.GetOutputPort("saturated").Eval(servo_context)
    law = servo.GetSubsystemByName("law")
    raw = law.get_output_port().Eval(servo.GetSubsystemContext(law, servo_context))
    assert len(calls) == 1, f"the model terms evaluated {len(calls)} times for tau, saturated and the law"
    effort = handles.arm.effort_limit_Nm
    assert 0 < saturated.sum() < 7, saturated
    assert np.array_equal(saturated, (np.abs(raw) > effort).astype(float))
    assert np.array_equal(tau, np.clip(raw, -effort, effort))
    # The law is eq. (8): the PD on [z − Δq, ż − Δq̇], gravity compensation and the feedforward of a
    # zero reading (the arm at rest at q0, the source's x_desired at t = 0).
    plant, n, gains = handles.plant, handles.arm.n, handles.gains
    source = handles.source
    e = plant.GetPositionsAndVelocities(plant.GetMyContextFromRoot(context)) - source.GetOutputPort("x_desired").Eval(
        source.GetMyContextFromRoot(context)
    )
    gravity = plant.CalcGravityGeneralizedForces(plant.GetMyContextFromRoot(context))
    expected = gains.inertia * (gains.K1 * (0.1 - e[:n]) + gains.K2 * (0.0 - e[n:])) - gravity
    np.testing.assert_allclose(raw, expected, rtol=1e-12, atol=1e-9)
