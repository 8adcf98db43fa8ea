"""The procedural n-joint serial arm (kernel_drake.robot.serial_arm): it loads as an arm with a sensor
weld and a tool frame, its kernel has dimension n − 6 where it is regular, and its effort limits
are what its docstring says."""

import tempfile
from pathlib import Path

import numpy as np
import pytest

from kernel_drake.kinematics import postures
from kernel_drake.kinematics.sensibility import sensibility
from kernel_drake.robot.arm import PAPER_START_Q_RAD, ArmConfig, load_arm
from kernel_drake.robot.serial_arm import serial_arm_urdf, write_serial_arm
from kernel_drake.sim.builder import build_diagram, run_built
from kernel_drake.sim.scenario import KernelConfig, Scenario
from kernel_drake.systems.servo import servo_inertia

JOINT_COUNTS = (7, 8, 9, 12)


@pytest.fixture(scope="module", params=JOINT_COUNTS, ids=lambda n: f"n={n}")
def serial(request, tmp_path_factory):
    n = request.param
    path = write_serial_arm(tmp_path_factory.mktemp(f"serial_{n}"), n)
    return n, path, load_arm(path)


def test_it_loads_as_an_n_joint_arm_with_a_sensor_weld_and_a_tool_frame(serial):
    n, path, arm = serial
    assert path.name == f"serial_{n}dof.urdf" and path.read_text() == serial_arm_urdf(n)
    assert arm.n == n and arm.joint_names == tuple(f"joint{i}" for i in range(1, n + 1))
    assert arm.sensor_joint is not None and arm.sensor_joint.name() == "ft_sensor"
    assert arm.tool_frame.name() == "tool"
    # The weld sits before the last joint: the sensor carries the last link and its own body.
    assert sorted(b.name() for b in arm.bodies_outboard_of_sensor()) == ["ft_sensor_link", f"link{n}"]
    assert np.all(np.isfinite(arm.effort_limit_Nm)), "every joint has an actuator with an effort limit"


def test_its_kernel_has_dimension_n_minus_6_at_a_regular_configuration(serial):
    n, _, arm = serial
    candidates = postures.uniform(arm, 50, np.random.default_rng(0), fraction=0.7)
    regular = [s for s in (sensibility(arm, q) for q in candidates) if s.sigma_min > 0.05]
    assert regular, f"no configuration with σ_min > 0.05 among 50 for n = {n}"
    assert regular[0].dim_sf0 == n - 6, f"kernel dimension {regular[0].dim_sf0} for n = {n}"
    # Stretched out along +x (q = 0) the arm is singular: the kernel gains a dimension.
    assert sensibility(arm, np.zeros(n)).dim_sf0 == n - 5


def test_effort_limits_are_2_5_times_the_worst_case_gravity_torque(serial):
    """At q = 0 every link extends horizontally: the pitch joints carry their worst-case gravity
    torque, which the limits exceed by 2.5× (rounded to 0.1 N·m; at least 5 N·m)."""
    n, _, arm = serial
    arm.plant.SetPositions(arm.context, np.zeros(n))
    ratio = 2.5 * np.abs(arm.plant.CalcGravityGeneralizedForces(arm.context)) / arm.effort_limit_Nm
    assert ratio.max() == pytest.approx(1.0, abs=0.005), f"2.5 |τ_g| / effort limit: {np.round(ratio, 4)}"
    assert arm.effort_limit_Nm.min() >= 5.0


def test_fewer_than_7_joints_is_refused():
    with pytest.raises(ValueError, match="n ≥ 7"):
        serial_arm_urdf(6)


def test_the_20_joint_arm_holds_still_from_t_0():
    """14 independent joints: the servo's diagonal inertia Ī is capped where M's diagonal overstates
    what a joint moves (`servo_inertia`), so no coupled mode outruns the servo and the integrator;
    simulated 0.2 s from a regular start, the arm holds its pose (it was stopped at t = 0.002 s)."""
    n = 20
    path = write_serial_arm(Path(tempfile.mkdtemp(prefix="serial20_")), n)
    arm = load_arm(path)
    candidates = postures.uniform(arm, 60, np.random.default_rng(0), fraction=0.7)
    q0 = max(candidates, key=lambda q: sensibility(arm, q).sigma_min)
    arm.plant.SetPositions(arm.context, q0)
    M = arm.plant.CalcMassMatrix(arm.context)
    lam_max = np.linalg.eigvals(np.linalg.solve(M, np.diag(servo_inertia(M)))).real.max()
    assert lam_max <= 5.0, f"λ_max(M⁻¹Ī) = {lam_max:.2f}: a coupled mode faster than √5 × the bandwidth"
    scenario = Scenario(
        name="serial_20dof",
        duration_s=0.2,
        arm=ArmConfig(model=str(path), q0_rad=q0.tolist()),
        kernel=KernelConfig(independent_joints=[f"joint{j}" for j in range(7, n + 1)], rate_rad_per_s=[0.1] * (n - 6)),
        pushes=[],
    )
    scenario.validate()
    run = run_built(scenario, *build_diagram(scenario))
    summary, logs = run.summary(), run.arrays()
    assert not summary["stats"].get("stopped_early"), summary["stats"]["stopped_early"]
    assert np.abs(logs["v_rad_per_s"]).max() < 1e-3 and not summary["torque_Nm"]["saturated"]
    assert summary["measured"]["orientation_error_rad"]["max"] < 1e-6


def test_the_servo_inertia_is_the_mass_matrix_diagonal_for_the_paper_arm():
    arm = load_arm()
    arm.plant.SetPositions(arm.context, np.array(PAPER_START_Q_RAD))
    M = arm.plant.CalcMassMatrix(arm.context)
    assert np.array_equal(servo_inertia(M), np.diagonal(M)), "the paper's gains are unchanged"
