"""A force/torque sensor weld inserted between two links of a third-party model (`arm.sensor_between`,
`kernel_drake.robot.sensor_weld`), models named by package (`package://`, `kernel_drake.robot.model_packages`),
and the shipped scenarios of two third-party arms with the paper's sensor feedforward."""

import importlib.metadata
import logging
import logging.handlers
import re

import numpy as np
import pytest
from pydrake.multibody.tree import JacobianWrtVariable, WeldJoint
from pydrake.systems.framework import DiagramBuilder

from kernel_drake.kinematics.postures import regular
from kernel_drake.kinematics.sensibility import sensibility
from kernel_drake.robot.arm import MODELS_DIR, ArmModelError, add_arm, load_arm
from kernel_drake.robot.model_packages import package_folder, package_uri, resolve_model
from kernel_drake.robot.sensor_weld import SENSOR_BODY, SENSOR_JOINT, SENSOR_MASS_KG, sensor_inertia
from kernel_drake.sim.builder import build_diagram, simulate
from kernel_drake.sim.scenario import ScenarioError, load_scenario, loads_scenario

from helpers import DIAGRAMS, assert_kernel_of_system_3


def _installed(name: str) -> bool:
    try:
        importlib.metadata.distribution(name)
    except importlib.metadata.PackageNotFoundError:
        return False
    return True


pytestmark = pytest.mark.skipif(
    not _installed("example-robot-data"),
    reason="example-robot-data (the third-party Panda and xArm 7 URDFs) is not installed: pip install -e '.[test]'",
)

ROBOTS = "package://example-robot-data/robots"
PANDA = f"{ROBOTS}/panda_description/urdf/panda.urdf"
PANDA_TOOL = "panda_hand_tcp"
PANDA_SENSOR = ["panda_link6", "panda_link7"]
PANDA_Q0 = [0.0, -np.pi / 4, 0.0, -3 * np.pi / 4, 0.0, np.pi / 2, np.pi / 4]  # Franka's "ready" pose
ARM8 = MODELS_DIR / "arm8_8dof.urdf"
SHIPPED = {"panda_frontal_push": "panda_joint7", "xarm7_frontal_push": "joint1"}  # and the kernel parameter


@pytest.fixture(scope="module")
def plain():
    return load_arm(PANDA, tool_frame=PANDA_TOOL)


@pytest.fixture(scope="module")
def panda():
    return load_arm(PANDA, tool_frame=PANDA_TOOL, sensor_between=PANDA_SENSOR)


# -- the weld ------------------------------------------------------------------------------------


def test_the_weld_sits_at_joint_7s_origin_and_joint_7_is_reparented_onto_it_unchanged(plain, panda):
    joint = panda.sensor_joint
    assert joint.name() == SENSOR_JOINT and isinstance(joint, WeldJoint)
    assert joint.parent_body().name() == "panda_link6" and joint.child_body().name() == SENSOR_BODY
    assert panda.sensor_frame.body().name() == SENSOR_BODY
    old, new = plain.joints[6], panda.joints[6]
    assert new.name() == "panda_joint7" and new.parent_body().name() == SENSOR_BODY
    assert new.child_body().name() == "panda_link7" and new.frame_on_child().name() == old.frame_on_child().name()
    assert np.array_equal(new.revolute_axis(), old.revolute_axis())
    for attribute in ("position_lower_limits", "position_upper_limits", "velocity_lower_limits",
                      "velocity_upper_limits", "acceleration_lower_limits", "acceleration_upper_limits",
                      "default_positions", "default_damping_vector"):  # fmt: skip
        assert np.array_equal(getattr(new, attribute)(), getattr(old, attribute)()), attribute
    # The sensor frame S is joint 7's parent-side frame, wherever the arm is.
    for q in regular(plain, 5, seed=3):
        plain.plant.SetPositions(plain.context, q)
        panda.plant.SetPositions(panda.context, q)
        X_WF = old.frame_on_parent().CalcPoseInWorld(plain.context)
        X_WS = panda.sensor_frame.CalcPoseInWorld(panda.context)
        assert np.allclose(X_WS.GetAsMatrix4(), X_WF.GetAsMatrix4(), atol=1e-14)
    # The actuators are the same, one per joint in chain order: joint 7's was re-added as it was.
    actuators = [panda.plant.get_joint_actuator(a) for a in panda.plant.GetJointActuatorIndices()]
    originals = [plain.plant.get_joint_actuator(a) for a in plain.plant.GetJointActuatorIndices()]
    assert [a.joint().name() for a in actuators] == list(panda.joint_names)
    for a, b in zip(actuators, originals):
        assert (a.name(), a.effort_limit(), a.default_rotor_inertia(), a.default_gear_ratio()) == (
            b.name(), b.effort_limit(), b.default_rotor_inertia(), b.default_gear_ratio())  # fmt: skip
    beyond = {b.name() for b in panda.bodies_outboard_of_sensor()}
    assert {"panda_link7", "panda_hand", "panda_leftfinger", "panda_rightfinger"} <= beyond
    assert "panda_link6" not in beyond


def test_kinematics_and_the_kernel_are_the_models(plain, panda):
    assert panda.joint_names == plain.joint_names and panda.plant.num_positions() == 7
    for q in regular(plain, 50, seed=5):
        assert np.allclose(panda.tool_pose(q).GetAsMatrix4(), plain.tool_pose(q).GetAsMatrix4(), atol=1e-13)
        s = sensibility(panda, q)
        assert s.dim_sf0 == 1 and not s.is_singular
        assert_kernel_of_system_3(s, q)
        assert np.linalg.norm(s.jacobian @ s.sf0) <= 1e-10, "J·D = 0"


def test_the_dynamics_differ_only_by_the_sensor_body(plain, panda):
    plant, context = panda.plant, panda.context
    M_S = sensor_inertia(panda.joints[6].revolute_axis())
    assert M_S.get_mass() == SENSOR_MASS_KG == plant.GetBodyByName(SENSOR_BODY).default_mass()
    for q in regular(plain, 10, seed=7):
        plain.plant.SetPositions(plain.context, q)
        plant.SetPositions(context, q)
        assert plant.CalcTotalMass(context) - plain.plant.CalcTotalMass(plain.context) == pytest.approx(0.3, abs=1e-12)
        # M(q) gains exactly the sensor body's J_Sᵀ·I_S·J_S (J_S: its spatial velocity in W, expressed in S;
        # I_S: its spatial inertia about So, in S).
        S = panda.sensor_frame
        W = plant.world_frame()
        J_S = plant.CalcJacobianSpatialVelocity(context, JacobianWrtVariable.kV, S, np.zeros(3), W, S)  # in S
        added = J_S.T @ M_S.CopyToFullMatrix6() @ J_S
        dM = plant.CalcMassMatrix(context) - plain.plant.CalcMassMatrix(plain.context)
        assert np.abs(dM - added).max() <= 1e-12, np.abs(dM - added).max()
        assert np.abs(added[6]).max() == 0.0, "joint 7, beyond the sensor, does not move it"


def test_the_reaction_forces_port_lists_the_joints_without_the_removed_ones(panda):
    """Why the sensor model finds the weld's entry by its position among the joints: re-creating
    panda_joint7 (and welding the fingers) left gaps in the JointIndex values."""
    plant = panda.plant
    indices = [int(j) for j in plant.GetJointIndices()]
    forces = plant.get_reaction_forces_output_port().Eval(plant.CreateDefaultContext())
    assert len(forces) == plant.num_joints() == len(indices) < max(indices) + 1
    assert indices.index(int(panda.sensor_joint.index())) < int(panda.sensor_joint.index())


def test_a_weld_anywhere_in_the_chain_or_before_a_fixed_joint_keeps_the_arm(plain):
    for between in (["panda_link3", "panda_link4"], ["panda_link7", "panda_link8"]):
        arm = load_arm(PANDA, tool_frame=PANDA_TOOL, sensor_between=between)
        assert arm.joint_names == plain.joint_names
        assert [j.position_start() for j in arm.joints] == list(range(7))
        assert arm.sensor_joint.parent_body().name() == between[0]
        for q in regular(plain, 5, seed=9):
            assert np.allclose(arm.tool_pose(q).GetAsMatrix4(), plain.tool_pose(q).GetAsMatrix4(), atol=1e-13)
    with_scene_graph = add_arm(builder=DiagramBuilder(), model_path=PANDA, tool_frame=PANDA_TOOL,
                               sensor_between=PANDA_SENSOR)  # fmt: skip
    assert with_scene_graph.sensor_joint.name() == SENSOR_JOINT


# -- refusals, one line each ---------------------------------------------------------------------


@pytest.mark.parametrize(
    ("between", "expected"),
    [
        (["panda_link6", "panda_link77"], "no link 'panda_link77' in the model (did you mean 'panda_link7'?)"),
        (["panda_lnk6", "panda_link7"], "no link 'panda_lnk6' in the model (did you mean 'panda_link6'?)"),
        (
            ["panda_link5", "panda_link7"],
            "link 'panda_link7' is not a child of 'panda_link5': its joint 'panda_joint7' connects it to 'panda_link6'",
        ),
        (["panda_link7", "panda_link6"], "link 'panda_link6' is not a child of 'panda_link7'"),
        (["panda_link6", "panda_link6"], "PARENT and CHILD are the same link 'panda_link6'"),
        (["panda_hand", "panda_link0"], "link 'panda_link0' is the model's base"),
        (["panda_link6"], "expected 2 link names [PARENT, CHILD], got 1"),
    ],
)
def test_wrong_links_are_one_line_errors_naming_the_file_and_the_field(between, expected):
    with pytest.raises(ArmModelError, match=re.escape(expected)) as error:
        load_arm(PANDA, tool_frame=PANDA_TOOL, sensor_between=between)
    message = str(error.value)
    assert re.match(r"^/\S+/panda\.urdf: arm\.sensor_between: ", message) and "\n" not in message, message


def test_a_model_with_its_own_ft_sensor_weld_refuses_another():
    assert load_arm(ARM8).sensor_joint.name() == SENSOR_JOINT
    with pytest.raises(ArmModelError, match=r"arm8_8dof\.urdf: arm\.sensor_between: the model already has its own "
                                            r"'ft_sensor' weld: leave arm\.sensor_between empty") as error:  # fmt: skip
        load_arm(ARM8, sensor_between=["link7", "link8"])
    assert "\n" not in str(error.value)


def test_the_scenario_field_is_checked_before_and_while_building():
    for bad in ("[panda_link6]", "[a, b, c]", "[panda_link6, panda_link6]", "['', panda_link7]"):
        with pytest.raises(ScenarioError, match=r"^<string>: arm\.sensor_between: expected \[\] or two different"):
            loads_scenario(f"arm: {{sensor_between: {bad}}}")
    scenario = loads_scenario(
        f"""
arm: {{model: "{PANDA}", tool_frame: {PANDA_TOOL}, q0_rad: {PANDA_Q0}, sensor_between: [panda_link6, panda_link9]}}
kernel: {{independent_joints: [panda_joint7]}}
""",
        source="my.yaml",
    )
    with pytest.raises(ScenarioError) as error:
        build_diagram(scenario)
    message = str(error.value)
    assert message.startswith("my.yaml: arm.model: ") and "\n" not in message
    assert "panda.urdf: arm.sensor_between: no link 'panda_link9' in the model" in message, message


# -- models named by package ---------------------------------------------------------------------


def test_package_uris_name_the_installed_package_not_its_folder(tmp_path):
    folder = package_folder("example-robot-data")
    assert (folder / "robots" / "panda_description" / "urdf" / "panda.urdf").is_file()
    path, packages = resolve_model(PANDA, None, ARM8)
    assert path == folder / "robots/panda_description/urdf/panda.urdf" and packages == {"example-robot-data": folder}
    # As a Path ("//" folded) or joined to a scenario's folder, it is still the URI.
    for text in ("package:/example-robot-data/x.urdf", "/some/scenarios/package:/example-robot-data/x.urdf"):
        assert package_uri(text) == "package://example-robot-data/x.urdf"
    assert package_uri(ARM8) is None and package_uri("models/arm.urdf") is None
    # package_paths first, as for meshes.
    (tmp_path / "urdf").mkdir()
    (tmp_path / "urdf" / "arm.urdf").write_text(ARM8.read_text())
    assert load_arm("package://my_arm/urdf/arm.urdf", package_paths={"my_arm": tmp_path}).n == 8
    cases = {
        "package://no_such_package_xyz/a.urdf": "unknown package 'no_such_package_xyz' (install the Python package",
        "package://example-robot-data/../../etc/passwd.urdf": "expected package://NAME/PATH, PATH inside the package",
        "package://example-robot-data/robots/none.urdf": "model file not found in package 'example-robot-data'",
        "package://example-robot-data": "expected package://NAME/PATH",
    }
    for uri, expected in cases.items():
        with pytest.raises(ArmModelError, match=re.escape(expected)) as error:
            load_arm(uri)
        assert "\n" not in str(error.value)


def test_a_missing_package_of_the_shipped_scenarios_names_the_extra_that_installs_it(tmp_path, monkeypatch):
    monkeypatch.delenv("AMENT_PREFIX_PATH", raising=False)
    nowhere = [str(tmp_path)]  # a search path without example-robot-data: as after a plain `pip install .`
    with pytest.raises(ArmModelError) as error:
        package_folder("example-robot-data", search_path=nowhere)
    assert str(error.value) == "package 'example-robot-data' is not installed (pip install 'kernel_drake[arms]')"
    with pytest.raises(ArmModelError, match=re.escape("unknown package 'no_such_package_xyz' (install the Python")):
        package_folder("no_such_package_xyz", search_path=nowhere)
    # The scenario's error line attaches the file and the field to it.
    text = (DIAGRAMS / "panda_frontal_push.yaml").read_text().replace("example-robot-data", "no-such-robot-data")
    with pytest.raises(ScenarioError, match=r"^my\.yaml: arm\.model: .*unknown package 'no-such-robot-data'"):
        build_diagram(loads_scenario(text, source="my.yaml"))


def test_drakes_warnings_about_the_tags_it_ignores_come_as_one_line_per_model():
    logger, held = logging.getLogger("drake"), logging.handlers.BufferingHandler(10_000)
    logger.addHandler(held)
    try:
        load_arm(f"{ROBOTS}/xarm_description/urdf/xarm7.urdf", tool_frame="link_eef")
    finally:
        logger.removeHandler(held)
    warnings = [r.getMessage() for r in held.buffer if r.levelno >= logging.WARNING]
    assert warnings == [
        "xarm7.urdf: Drake ignored 14 URDF tags it does not support (friction ×7, mechanicalReduction ×7)"
    ]


# -- the sensor reads the push; the feedforward holds it -----------------------------------------


def constant_push_run(direction="left", feedforward="sensor_frame", point=(0.02, -0.03, -0.05)):
    """The Panda held at its ready pose (no self-motion) under a constant 10 N push near the tool."""
    return simulate(
        loads_scenario(f"""
duration_s: 1.5
arm: {{model: "{PANDA}", tool_frame: {PANDA_TOOL}, q0_rad: {PANDA_Q0}, sensor_between: {PANDA_SENSOR}}}
kernel: {{independent_joints: [panda_joint7], rate_rad_per_s: [0.0]}}
servo: {{force_feedforward: {feedforward}}}
pushes: [{{direction: {direction}, peak_N: 10.0, start_s: 0.1, rise_s: 0.2, hold_s: 5.0, fall_s: 0.0,
          point_m: {list(point)}}}]
""")
    )


def applied_wrench_in_sensor_frame(arm, q, f_W, point_B):
    """The push as a wrench about the sensor origin, in the sensor frame (torque, force)."""
    plant, context = arm.plant, arm.context
    plant.SetPositions(context, q)
    X_WS = arm.sensor_frame.CalcPoseInWorld(context)
    p_W = arm.last_body.body_frame().CalcPoseInWorld(context).multiply(np.asarray(point_B))
    R_SW = X_WS.rotation().inverse().matrix()
    return np.concatenate([R_SW @ np.cross(p_W - X_WS.translation(), f_W), R_SW @ f_W])


@pytest.mark.parametrize("direction", ["frontal", "below", "left"])
def test_the_inserted_sensor_reads_the_applied_wrench_in_its_frame_within_2_percent(panda, direction):
    point = (0.02, -0.03, -0.05)
    run = constant_push_run(direction, point=point)
    assert np.linalg.norm(run.push_W_N[-1]) == pytest.approx(10.0)
    expected = applied_wrench_in_sensor_frame(panda, run.q_rad[-1], run.push_W_N[-1], point)
    assert np.allclose(expected, run.applied_wrench_S[-1], atol=1e-12)
    reading = run.wrench_sensor[-1]
    assert np.linalg.norm(reading[3:] - expected[3:]) <= 0.02 * np.linalg.norm(expected[3:]), (reading, expected)
    assert np.linalg.norm(reading[:3] - expected[:3]) <= 0.02 * np.linalg.norm(expected[:3]), (reading, expected)


def test_the_feedforward_makes_the_tool_deflection_under_a_push_smaller():
    deflection = {}
    for feedforward in ("none", "sensor_frame"):
        run = constant_push_run("left", feedforward)
        assert not run.saturated.any()
        deflection[feedforward] = np.linalg.norm(run.position_error_m["measured"][-1])
    assert deflection["sensor_frame"] < 0.2 * deflection["none"], deflection


# -- the shipped scenarios -----------------------------------------------------------------------


@pytest.mark.parametrize("name", sorted(SHIPPED))
def test_a_shipped_third_party_scenario_holds_the_arm_and_moves_it_along_its_kernel(name):
    path = DIAGRAMS / f"{name}.yaml"
    assert "site-packages" not in path.read_text()
    scenario = load_scenario(path)
    assert scenario.arm.model.startswith(ROBOTS) and len(scenario.arm.sensor_between) == 2
    assert scenario.servo.force_feedforward == "sensor_frame"
    run = simulate(scenario)
    assert run.stats["stopped_early"] is None and not run.saturated.any()
    assert len(run.anchor_times) == round(scenario.duration_s / scenario.kernel.period_s)
    # The kernel moves the arm: the kernel parameter travels its rate × the duration.
    k = run.joint_names.index(SHIPPED[name])
    travel = run.q_rad[-1, k] - run.q_rad[0, k]
    assert travel == pytest.approx(scenario.kernel.rate_rad_per_s[0] * scenario.duration_s, rel=0.02)
    # The servo holds it on the kernel trajectory, and the tool at its pose, through the push.
    angle, dp = run.deviation()
    assert np.abs(run.tracking_error_rad).max() < 0.012
    assert angle.max() < 0.012 and np.abs(dp).max() < 1e-3, (angle.max(), np.abs(dp).max())
    assert run.orientation_error_rad["theoretical"].max() < 2e-3
    # The inserted sensor reads the push while it is held, plus the inertial forces of the bodies
    # beyond it: steady ones of the self-motion (the Panda's swings joint 1 at about 0.4 rad/s) and,
    # just after each anchor, those of the step in the desired velocity.
    held = (run.t_s > 0.9) & (run.t_s < 2.25)  # the push is held over [0.8, 2.3] s
    assert np.linalg.norm(run.push_W_N[held], axis=1) == pytest.approx(10.0)
    error = np.linalg.norm(run.wrench_sensor[held, 3:] - run.applied_wrench_S[held, 3:], axis=1)
    assert np.median(error) < 0.3 and error.max() < 1.0, (np.median(error), error.max())
