"""The all-C++ reference diagram (benchmarks.reference): build it for a short frontal-push run,
simulate it, assert physics.

The run: paper_frontal_push shortened to 0.8 s, its 10 N push moved to start at 0.1 s (full from
0.4 s), so that the push is held for the last 0.4 s (16 time constants 1/ω of the servo).
"""

import numpy as np
import pytest
from pydrake.multibody.plant import DiscreteContactApproximation
from pydrake.multibody.tree import JacobianWrtVariable

from benchmarks import levers
from benchmarks.reference import build_reference, desired_trajectory, make_reference_simulator
from kernel_drake.experiments import paper
from kernel_drake.sim.builder import build_diagram, simulate
from kernel_drake.sim.scenario import load_scenario
from kernel_drake.systems.pushes import DIRECTIONS_W

# Measured: 4.06e-3 rad (joint 3, under the held push; the same over the full 3 s run). The
# reference has neither eq. (7)'s corrections nor the sensor's force feedforward, so under the push
# it deflects by its PD stiffness, kp⁻¹·Jᵀ·F (4.05e-3 rad at joint 3), where ours stays within
# 1e-3 rad of q_d; the bound leaves 50 % for that deflection and the tracking differences.
MAX_Q_DIFFERENCE_RAD = 6e-3
# Without the push the reference follows our q_d as a PD + gravity compensation does: its lag on
# the kernel trajectory's start (a step of q̇_d) measured 2.4e-3 rad.
MAX_TRACKING_ERROR_RAD = 4e-3


@pytest.fixture(scope="module")
def scenario():
    s = load_scenario(paper.scenario_path("paper_frontal_push"))
    s.duration_s = 0.8
    s.pushes[0].start_s = 0.1
    return s


@pytest.fixture(scope="module")
def ours(scenario):
    return simulate(scenario)


def run_reference(scenario, ours, **options):
    reference = build_reference(scenario, desired_trajectory(ours), **options)
    simulator = make_reference_simulator(scenario, reference)
    simulator.Initialize()
    simulator.AdvanceTo(scenario.duration_s)
    return reference, reference.q_rad(simulator)


@pytest.fixture(scope="module")
def pushed(scenario, ours):
    return run_reference(scenario, ours)


@pytest.fixture(scope="module")
def unpushed(scenario, ours):
    return run_reference(scenario, ours, push=False)


def test_the_reference_tracks_our_run(ours, pushed):
    _, q_ref = pushed
    assert q_ref.shape == ours.q_rad.shape, "logged at our log period over the same duration"
    worst = np.abs(q_ref - ours.q_rad).max()
    assert worst <= MAX_Q_DIFFERENCE_RAD, f"max |q_ref − q_ours| = {worst:.2e} rad"


def test_without_the_push_the_reference_follows_our_desired_trajectory(ours, unpushed):
    _, q_ref = unpushed
    lag = np.abs(q_ref - ours.q_d_rad).max()
    assert lag <= MAX_TRACKING_ERROR_RAD, f"max |q_ref − q_d| = {lag:.2e} rad without the push"


def test_its_gains_are_the_servo_pd_in_newton_metres(pushed, scenario):
    """kp = Ī·ω², kd = Ī·2ζω with Ī = diag M(q0): the servo's default ω = 40 rad/s, ζ = 1."""
    reference, _ = pushed
    arm = reference.arm
    plant, context = arm.plant, arm.plant.CreateDefaultContext()
    plant.SetPositions(context, reference.q0)
    inertia = plant.CalcMassMatrix(context).diagonal()
    omega, zeta = scenario.servo.bandwidth_rad_per_s, scenario.servo.damping_ratio
    np.testing.assert_allclose(reference.kp, inertia * omega**2, rtol=1e-12)
    np.testing.assert_allclose(reference.kd, inertia * 2 * zeta * omega, rtol=1e-12)


def test_a_held_push_deflects_it_by_its_pd_stiffness(scenario, pushed, unpushed):
    """Gravity is compensated at the measured q, so at rest under the held push F (at the push
    point p of the last link) the PD alone resists: q_push − q_no_push = kp⁻¹·J_p(q)ᵀ·F."""
    reference, q_push = pushed
    _, q_free = unpushed
    push = scenario.pushes[0]
    arm = reference.arm
    plant, context = arm.plant, arm.plant.CreateDefaultContext()
    plant.SetPositions(context, q_push[-1])
    J = plant.CalcJacobianTranslationalVelocity(
        context,
        JacobianWrtVariable.kV,
        arm.last_body.body_frame(),
        np.asarray(push.point_m),
        plant.world_frame(),
        plant.world_frame(),
    )
    predicted = J.T @ (push.peak_N * np.asarray(DIRECTIONS_W[push.direction])) / reference.kp
    deflection = q_push[-1] - q_free[-1]
    assert np.abs(predicted).max() > 2e-3, "the push deflects the arm measurably"
    np.testing.assert_allclose(
        deflection, predicted, atol=1e-4, err_msg="deflection under the held 10 N push against kp⁻¹·Jᵀ·F (rad)"
    )


@pytest.mark.parametrize(
    "sensor, system",
    [("cpp", "reference.sensor"), ("python", "force_sensor"), ("minimal", "reference.minimal_sensor")],
)
def test_a_sensor_reads_the_reaction_forces_without_changing_the_motion(scenario, ours, pushed, sensor, system):
    reference, q_ref = run_reference(scenario, ours, sensor=sensor)
    assert reference.diagram.HasSubsystemNamed(system)
    np.testing.assert_allclose(q_ref, pushed[1], rtol=0, atol=1e-12, err_msg=f"sensor={sensor!r}")


def test_the_systems_are_named_and_an_unknown_sensor_is_refused(scenario, ours, pushed, unpushed):
    names = {system.get_name() for system in pushed[0].diagram.GetSystems()}
    assert {
        "reference.pid",
        "reference.gravity",
        "reference.tau",
        "reference.x_desired",
        "reference.zoh",
        "reference.log.x",
        "pushes",
    } <= names
    assert not unpushed[0].diagram.HasSubsystemNamed("pushes")
    with pytest.raises(ValueError, match="sensor"):
        build_reference(scenario, desired_trajectory(ours), sensor="fortran")


def test_a_plant_configuration_makes_ours_and_the_reference_discrete(scenario, ours, pushed):
    """The discrete-plant arrangement (benchmark section 9) reaches both diagrams' plants; without
    it both are continuous."""
    parts = levers.discrete_plant_parts(0.001, "tamsi")
    reference = build_reference(scenario, desired_trajectory(ours), push=False, plant_config=parts.plant_config)
    _, handles = build_diagram(scenario, parts=parts)
    for plant in (reference.arm.plant, handles.plant):
        assert plant.time_step() == 0.001
        assert plant.get_discrete_contact_approximation() == DiscreteContactApproximation.kTamsi
    _, continuous = build_diagram(scenario)
    assert pushed[0].arm.plant.time_step() == continuous.plant.time_step() == 0.0


def test_the_floors_minimal_sensor_logs_the_sensor_joints_reaction_wrench(scenario, ours):
    """The floor's one Python crossing per sample reads the physics our sensor reads: the weld's
    reaction wrench, which under the held push carries the push's force."""
    reference = build_reference(scenario, desired_trajectory(ours), sensor="minimal")
    simulator = make_reference_simulator(scenario, reference)
    simulator.AdvanceTo(scenario.duration_s)
    diagram, context = reference.diagram, simulator.get_context()
    plant = reference.arm.plant
    log = diagram.GetSubsystemByName("reference.log.wrench").FindLog(context)
    indices = list(plant.GetJointIndices())
    joint = indices.index(reference.arm.sensor_joint.index())
    reactions = plant.get_reaction_forces_output_port().Eval(plant.GetMyContextFromRoot(context))
    now = reactions[joint].get_coeffs()  # the last logged value is the sample one servo period earlier
    np.testing.assert_allclose(log.data()[:, -1], now, rtol=0, atol=0.01 * np.linalg.norm(now))
    force_N = np.linalg.norm(log.data()[3:, -1])
    assert 5.0 < force_N < 50.0, f"the weld carries the outboard weight and the 10 N push: |f| = {force_N:.2f} N"
