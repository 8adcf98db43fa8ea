"""Arms other than the paper's: our 8-joint model (two kernel parameters), a third-party Franka
Panda from PyPI (example-robot-data), and third-party model quirks (no transmissions, missing
inertias, collision meshes Drake cannot use, gripper joints, package:// URIs)."""

import copy
import json
import re
from pathlib import Path

import numpy as np
import pytest
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.framework import DiagramBuilder

from kernel_drake.kinematics.postures import regular
from kernel_drake.kinematics.sensibility import (
    SingularConfigurationError,
    jacobian,
    kernel_direction_from_jacobian,
    sensibility,
)
from kernel_drake.robot.arm import MODELS_DIR, ArmModelError, add_arm, load_arm
from kernel_drake.sim.builder import simulate
from kernel_drake.sim.scenario import load_scenario, loads_scenario

from helpers import ROOT, assert_kernel_of_system_3, panda_urdf, run_script

ARM8 = MODELS_DIR / "arm8_8dof.urdf"
ARM8_Q0 = np.array([0.0, 0.3, -0.3, 0.55, -0.05, -1.1, 0.3, -0.6])  # kernel-drake choose-start-arm8
ARM8_INDEPENDENT = ("joint3", "joint8")
ARM8_RATES = np.array([0.25876, -0.25876])
ARM8_SCENARIOS = sorted((ROOT / "diagrams").glob("arm8_*.yaml"))


PANDA = panda_urdf()
PANDA_TOOL = "panda_hand_tcp"
PANDA_Q0 = np.array([0.0, -np.pi / 4, 0.0, -3 * np.pi / 4, 0.0, np.pi / 2, np.pi / 4])  # Franka's "ready" pose
PANDA_INDEPENDENT = ("panda_joint7",)
needs_panda = pytest.mark.skipif(
    PANDA is None,
    reason="example-robot-data (the third-party Franka Panda URDF) is not installed: pip install -e '.[test]'",
)


@pytest.fixture(scope="module")
def arm8():
    return load_arm(ARM8)


@pytest.fixture(scope="module")
def panda():
    if PANDA is None:
        pytest.skip("example-robot-data is not installed")
    return load_arm(PANDA, tool_frame=PANDA_TOOL)


@pytest.fixture(scope="module", params=["arm8", pytest.param("panda", marks=needs_panda)])
def case(request, arm8):
    """(arm, indices of the independent joints) for each arm under test."""
    if request.param == "arm8":
        return arm8, [arm8.joint_index(name) for name in ARM8_INDEPENDENT]
    arm = request.getfixturevalue("panda")
    return arm, [arm.joint_index(name) for name in PANDA_INDEPENDENT]


# -- the sensibility library on n = 8 and on a third-party arm --------------------------------


def test_kernel_and_fibrations_at_200_random_configurations(case):
    arm, independent = case
    n, driven = arm.n, 0
    for q in regular(arm, 200, seed=11):
        s = sensibility(arm, q)
        assert s.dim_sf0 == n - 6 and not s.is_singular, f"dim SF_0 = {s.dim_sf0} at q = {q}"
        assert_kernel_of_system_3(s, q)

        # The four fibrations: dimensions by the docstring's formulas, then their properties.
        ker_A, ker_L = s.eig_A.kernel.shape[1], s.eig_L.kernel.shape[1]
        dims = [b.shape[1] for b in (s.sf0, s.sf_p0, s.sf_r0, s.sf_pr)]
        assert dims == [n - 6, ker_L - (n - 6), ker_A - (n - 6), n - (ker_A + ker_L - (n - 6))], dims
        assert dims == [n - 6, 3, 3, 0], dims
        for basis in (s.sf0, s.sf_p0, s.sf_r0, s.sf_pr):
            assert np.allclose(basis.T @ basis, np.eye(basis.shape[1]), atol=1e-9)
        assert np.linalg.norm(s.L @ s.sf_p0) <= 1e-9  # keeps the orientation,
        assert np.linalg.svd(s.A @ s.sf_p0, compute_uv=False).min() > 1e-6  # moves the position
        assert np.linalg.norm(s.sf0.T @ s.sf_p0) <= 1e-9
        assert np.linalg.norm(s.A @ s.sf_r0) <= 1e-9  # keeps the position,
        assert np.linalg.svd(s.L @ s.sf_r0, compute_uv=False).min() > 1e-6  # moves the orientation
        assert np.linalg.norm(s.sf0.T @ s.sf_r0) <= 1e-9
        assert np.linalg.matrix_rank(np.hstack([s.sf0, s.sf_p0, s.sf_r0, s.sf_pr]), tol=1e-8) == n

        # The fast route with the scenario's independent joints: J·D = 0, D[independent] = I.
        try:
            D = kernel_direction_from_jacobian(s.jacobian, independent)
        except SingularConfigurationError:
            # Allowed only where these joints barely drive the kernel (their block of SF_0 is singular).
            assert np.linalg.svd(s.sf0[independent], compute_uv=False).min() < 1e-2, q
            continue
        driven += 1
        assert D.shape == (n, n - 6)
        assert np.allclose(D[independent], np.eye(n - 6), atol=0.0)
        assert np.linalg.norm(s.jacobian @ D) <= 1e-10 * max(1.0, np.linalg.norm(D)), f"J·D at q = {q}"
        assert np.allclose(D, s.kernel_direction(independent), rtol=1e-6, atol=1e-8)
    assert driven >= 190, f"the independent joints drove the kernel at only {driven} of 200 configurations"


def test_print_the_kernel_dimension_of_each_arm(arm8):
    arms = {
        "vs6354b_7dof (paper)": (load_arm(), [0.0, 0.35, 0.7, 0.4, -1.2, 0.65, 0.3]),
        "arm8_8dof (ours)": (arm8, ARM8_Q0),
    }
    if PANDA is not None:
        arms["Franka Panda (example-robot-data)"] = (load_arm(PANDA, tool_frame=PANDA_TOOL), PANDA_Q0)
    for name, (arm, q0) in arms.items():
        s = sensibility(arm, q0)
        dims = [b.shape[1] for b in (s.sf0, s.sf_p0, s.sf_r0, s.sf_pr)]
        print(
            f"{name}: n = {arm.n}, dim SF_0 = {s.dim_sf0} (n - 6 = {arm.n - 6}); "
            f"SF_0, SF_p0, SF_r0, SF_pr = {dims}; sigma_min = {s.sigma_min:.3f} at the start"
        )
        assert s.dim_sf0 == arm.n - 6 and sum(dims) == arm.n


# -- the 8-joint model ------------------------------------------------------------------------


def test_arm8_model_has_limits_damping_drives_sensor_and_tool(arm8):
    plant = arm8.plant
    assert arm8.n == 8 and arm8.joint_names == tuple(f"joint{i}" for i in range(1, 9))
    assert np.all(np.isfinite(arm8.q_lower_rad)) and np.all(arm8.q_upper_rad > arm8.q_lower_rad)
    assert np.all(np.isfinite(arm8.v_limit_rad_per_s)) and np.all(np.isfinite(arm8.effort_limit_Nm))
    assert all(j.default_damping() > 0 for j in arm8.joints)
    assert arm8.added_actuators == () and arm8.welded_joints == ()
    reflected = [plant.get_joint_actuator(a).default_reflected_inertia() for a in plant.GetJointActuatorIndices()]
    assert min(reflected) > 0.02, "every drive adds rotor_inertia·ratio² to the mass matrix"
    # The sensor weld sits between link7 and the body of the last joint.
    assert arm8.sensor_joint.parent_body().name() == "link7"
    assert arm8.sensor_joint.child_body().name() == "ft_sensor_link"
    assert arm8.joints[-1].parent_body().name() == "ft_sensor_link"
    assert arm8.last_body.name() == "link8"
    assert {b.name() for b in arm8.bodies_outboard_of_sensor()} == {"ft_sensor_link", "link8"}
    # No axis layout singular at ordinary postures: not even the zero configuration is singular.
    assert sensibility(arm8, np.zeros(8)).sigma_min > 0.1, "the zero configuration is not singular either"


def test_arm8_start_configuration_is_non_singular_far_from_limits_and_slow(arm8):
    s = sensibility(arm8, ARM8_Q0)
    assert s.sigma_min > 0.15
    assert np.all(ARM8_Q0 - arm8.q_lower_rad > 0.9) and np.all(arm8.q_upper_rad - ARM8_Q0 > 0.9)
    independent = [arm8.joint_index(name) for name in ARM8_INDEPENDENT]
    dependent = [j for j in range(8) if j not in independent]
    assert np.linalg.svd(s.jacobian[:, dependent], compute_uv=False).min() > 0.15, "D is well-conditioned"
    D = s.kernel_direction(independent)
    print("arm8 kernel directions at the start (joints 3 and 8 at unit rate):\n", np.round(D, 3))
    qdot = D @ ARM8_RATES
    assert np.all(np.abs(qdot) < 0.2 * arm8.v_limit_rad_per_s), qdot
    p = arm8.tool_pose(ARM8_Q0).translation()
    assert p[0] > 0.35 and 0.1 < p[2] < 0.4, "the tool in front of the base at working height"


def short(scenario, *, duration_s=0.3, period_s=0.1):
    """The scenario cut to `duration_s`, re-anchored every `period_s` if it re-anchors at all,
    its pushes moved to start at 0.05 s and reach their peak at 0.15 s."""
    scenario.duration_s = duration_s
    if scenario.kernel.period_s > 0:
        scenario.kernel.period_s = period_s
    for push in scenario.pushes:
        push.start_s, push.rise_s = 0.05, 0.1
    return scenario


def check_anchors(arm, run, independent, rates, expected):
    assert len(run.anchor_times) == expected, run.anchor_times
    for count in np.unique(run.anchor_count):
        i = np.flatnonzero(run.anchor_count == count)[0]
        q_a, qdot = run.anchor_q_rad[i], run.v_d_rad_per_s[i]
        assert np.linalg.norm(qdot) > 0.1
        assert np.linalg.norm(jacobian(arm, q_a) @ qdot) <= 1e-9, count
        assert np.allclose(qdot[independent], rates, rtol=1e-12)


@pytest.mark.parametrize("path", ARM8_SCENARIOS, ids=lambda p: p.stem)
def test_arm8_scenario_builds_runs_and_moves_along_the_kernel(arm8, path):
    scenario = load_scenario(path)
    assert Path(scenario.arm.model) == ARM8.resolve()
    assert scenario.kernel.independent_joints == list(ARM8_INDEPENDENT)
    period = short(scenario).kernel.period_s
    run = simulate(scenario)
    assert run.q_rad.shape[1] == 8 and np.isfinite(run.q_rad).all()
    expected = 1 if period == 0 else round(scenario.duration_s / period)
    independent = [arm8.joint_index(name) for name in ARM8_INDEPENDENT]
    check_anchors(arm8, run, independent, ARM8_RATES, expected)
    assert not run.saturated.any()
    # The servo tracks the kernel trajectory: the measured tool pose stays at the theoretical one.
    angle, dp = run.deviation()
    assert angle.max() < 0.01 and np.abs(dp).max() < 2e-3, (angle.max(), np.abs(dp).max())
    # The theoretical pose drifts only to second order over 0.3 s.
    assert run.orientation_error_rad["theoretical"].max() < 5e-3
    if scenario.pushes:
        assert np.linalg.norm(run.push_W_N[-1]) == pytest.approx(10.0)
        # The sensor beyond the 7th body reads the push on the 8th (inertial forces aside).
        assert np.linalg.norm(run.wrench_sensor[-1, 3:]) == pytest.approx(10.0, abs=0.3)
    else:
        assert np.abs(run.push_W_N).max() == 0.0


def test_arm8_scenario_runs_with_the_run_scenario_script(tmp_path):
    text = (ROOT / "diagrams" / "arm8_frontal_push.yaml").read_text()
    text = text.replace("duration_s: 3.0", "duration_s: 0.3").replace("../models/arm8_8dof.urdf", str(ARM8))
    scenario = tmp_path / "arm8_short.yaml"
    scenario.write_text(text)
    result = run_script("run_scenario", scenario, "--out", tmp_path / "out")
    assert result.returncode == 0, result.stderr
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["scenario"] == "arm8_frontal_push" and summary["kernel"]["anchors"] == 1
    assert np.load(tmp_path / "out" / "logs.npz")["q_rad"].shape[1] == 8


# -- the third-party Panda ---------------------------------------------------------------------


@needs_panda
def test_panda_loads_with_actuators_added_fingers_welded_and_visual_meshes_only(panda):
    assert panda.n == 7 and panda.plant.num_positions() == 7
    assert panda.joint_names == tuple(f"panda_joint{i}" for i in range(1, 8))
    assert set(panda.welded_joints) == {"panda_finger_joint1", "panda_finger_joint2"}
    assert panda.added_actuators == panda.joint_names, "the URDF has no <transmission>"
    assert np.allclose(panda.effort_limit_Nm, [87, 87, 87, 87, 12, 12, 12]), "from <limit effort>"
    assert panda.sensor_joint is None
    builder = DiagramBuilder()
    arm = add_arm(builder=builder, model_path=PANDA, tool_frame=PANDA_TOOL)
    inspector = arm.scene_graph.model_inspector()
    from pydrake.geometry import Role

    assert inspector.NumGeometriesWithRole(Role.kProximity) == 0
    assert inspector.NumGeometriesWithRole(Role.kIllustration) >= 10, "the .dae visuals are kept"


@needs_panda
def test_panda_scenario_runs_along_its_kernel_under_a_push():
    scenario = loads_scenario(f"""
name: panda_frontal_push
arm: {{model: {PANDA}, tool_frame: {PANDA_TOOL}, q0_rad: {PANDA_Q0.tolist()}}}
kernel: {{independent_joints: {list(PANDA_INDEPENDENT)}, rate_rad_per_s: [0.25876], period_s: 1.0}}
servo: {{force_feedforward: none}}   # no F/T sensor in this model
pushes: [{{direction: frontal, peak_N: 10.0}}]
""")
    run = simulate(short(scenario))
    arm = load_arm(PANDA, tool_frame=PANDA_TOOL)
    check_anchors(arm, run, [arm.joint_index(PANDA_INDEPENDENT[0])], [0.25876], 3)
    assert np.linalg.norm(run.push_W_N[-1]) == pytest.approx(10.0)
    angle, dp = run.deviation()
    assert angle.max() < 0.02 and np.abs(dp).max() < 5e-3, (angle.max(), np.abs(dp).max())


# -- third-party model quirks, on variants of the 8-joint model ----------------------------------

ARM8_TEXT = ARM8.read_text()
OBJ = "v 0 0 0\nv 0.02 0 0\nv 0 0.02 0\nv 0 0 0.02\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"
STL = """solid tet
facet normal 0 0 -1
outer loop
vertex 0 0 0
vertex 0 0.02 0
vertex 0.02 0 0
endloop
endfacet
endsolid tet
"""


def variant(tmp_path, text, name="variant.urdf"):
    path = tmp_path / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def without_transmissions(text):
    return re.sub(r"\s*<transmission .*?</transmission>", "", text, flags=re.S)


def add_to_link(text, link, xml):
    head, tail = text.split(f'<link name="{link}">', 1)
    return f'{head}<link name="{link}">\n{xml}{tail}'


def test_a_model_without_transmissions_gets_one_actuator_per_joint(tmp_path):
    path = variant(tmp_path, without_transmissions(ARM8_TEXT))
    arm = load_arm(path)
    assert arm.added_actuators == arm.joint_names
    assert np.allclose(arm.effort_limit_Nm, load_arm(ARM8).effort_limit_Nm), "from each joint's <limit effort>"
    plant = arm.plant
    assert [plant.get_joint_actuator(a).joint().name() for a in plant.GetJointActuatorIndices()] == list(
        arm.joint_names
    )
    # It simulates: the servo drives the added actuators. Without the drives' reflected inertia the
    # gain rule (diag of the mass matrix) makes the light wrist joints softer: they lag more.
    errors = {}
    for model in (path, ARM8):
        scenario = loads_scenario(f"""
arm: {{model: {model}, q0_rad: {ARM8_Q0.tolist()}}}
kernel: {{independent_joints: [joint3, joint8], rate_rad_per_s: [0.25876, -0.25876]}}
""")
        scenario.duration_s = 0.2
        run = simulate(scenario)
        assert np.abs(run.tau_Nm[-1]).max() > 1.0, "it holds the arm's weight"
        errors[model] = np.abs(run.tracking_error_rad).max(axis=0)
    assert errors[path].max() < 0.05
    assert errors[path][7] > 2.0 * errors[ARM8][7], errors


def test_a_joint_without_actuator_or_effort_limit_is_an_error_unless_a_default_is_given(tmp_path):
    text = without_transmissions(ARM8_TEXT).replace(
        'effort="20" velocity="3.1"/>\n    <dynamics damping="0.2"/>\n  </joint>\n  <joint name="joint6"',
        'velocity="3.1"/>\n    <dynamics damping="0.2"/>\n  </joint>\n  <joint name="joint6"',
    )
    assert text.count('effort="') == 7
    path = variant(tmp_path, text)
    with pytest.raises(ArmModelError, match=r"joint 'joint5' has no actuator and no effort limit") as error:
        load_arm(path)
    assert str(path) in str(error.value) and "\n" not in str(error.value)
    arm = load_arm(path, default_effort_limit_Nm=7.5)
    assert arm.effort_limit_Nm[4] == 7.5 and arm.effort_limit_Nm[5] == 20.0


@pytest.mark.parametrize("how", ["zero mass", "no inertial"])
def test_a_moving_link_without_mass_is_an_error_naming_the_link(tmp_path, how):
    link5 = re.search(r'<link name="link5">.*?</link>', ARM8_TEXT, flags=re.S).group(0)
    if how == "zero mass":
        broken = re.sub(r'<mass value="[^"]+"/>', '<mass value="0"/>', link5)
        broken = re.sub(r"<inertia [^>]+/>", '<inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>', broken)
    else:
        broken = re.sub(r"\s*<inertial>.*?</inertial>", "", link5, flags=re.S)
    path = variant(tmp_path, ARM8_TEXT.replace(link5, broken))
    for load in (lambda: load_arm(path), lambda: add_arm(builder=DiagramBuilder(), model_path=path)):
        with pytest.raises(ArmModelError, match=r"the link moved by 'joint5' \(link5\) has no mass/inertia") as error:
            load()
        message = str(error.value)
        assert message.startswith(f"{path}: ") and "\n" not in message


def test_an_stl_collision_mesh_loads_with_add_arm_as_visual_only(tmp_path):
    (tmp_path / "meshes").mkdir()
    (tmp_path / "meshes" / "tet.stl").write_text(STL)
    (tmp_path / "meshes" / "tet.obj").write_text(OBJ)
    text = add_to_link(
        ARM8_TEXT,
        "link5",
        """    <collision>
      <geometry><mesh filename="meshes/tet.stl"/></geometry>
    </collision>
    <visual name="relative_mesh">
      <geometry><mesh filename="meshes/tet.obj"/></geometry>
    </visual>
""",
    )
    path = variant(tmp_path, text)
    # Drake itself refuses the .stl collision mesh once a SceneGraph is attached ...
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=0.0), DiagramBuilder())
    with pytest.raises(RuntimeError, match=r"\.stl"):
        Parser(plant).AddModels(str(path))
    # ... add_arm drops it and keeps the visual, whose relative path still resolves.
    from pydrake.geometry import Mesh, Role

    arm = add_arm(builder=DiagramBuilder(), model_path=path)
    inspector = arm.scene_graph.model_inspector()
    assert inspector.NumGeometriesWithRole(Role.kProximity) == 0
    meshes = [
        inspector.GetShape(g)
        for g in inspector.GetAllGeometryIds(Role.kIllustration)
        if isinstance(inspector.GetShape(g), Mesh)
    ]
    assert [Path(m.source().path()) for m in meshes] == [(tmp_path / "meshes" / "tet.obj").resolve()]
    assert arm.n == 8 and load_arm(path).n == 8


def test_package_uris_resolve_from_the_models_own_folders_or_package_paths(tmp_path):
    package = tmp_path / "my_arm_description"
    (package / "meshes").mkdir(parents=True)
    (package / "meshes" / "tet.obj").write_text(OBJ)
    visual = '    <visual>\n      <geometry><mesh filename="package://my_arm_description/meshes/tet.obj"/></geometry>\n    </visual>\n'
    # The ROS layout: the model inside a folder named after its package.
    path = variant(package, add_to_link(ARM8_TEXT, "link8", visual), name="urdf/arm.urdf")
    assert add_arm(builder=DiagramBuilder(), model_path=path).n == 8
    # Elsewhere, package_paths tells where the package is; without it, a one-line error.
    elsewhere = variant(tmp_path, add_to_link(ARM8_TEXT, "link8", visual), name="elsewhere/arm.urdf")
    with pytest.raises(ArmModelError, match="unknown package 'my_arm_description'") as error:
        add_arm(builder=DiagramBuilder(), model_path=elsewhere)
    assert "\n" not in str(error.value) and str(elsewhere) in str(error.value)
    assert add_arm(builder=DiagramBuilder(), model_path=elsewhere, package_paths={"my_arm_description": package}).n == 8


def test_gripper_joints_off_the_chain_are_welded_at_their_default_position(tmp_path, arm8):
    fingers = """
  <link name="finger_left">
    <inertial><mass value="0.05"/><inertia ixx="1e-6" ixy="0" ixz="0" iyy="1e-6" iyz="0" izz="1e-6"/></inertial>
  </link>
  <link name="finger_right">
    <inertial><mass value="0.05"/><inertia ixx="1e-6" ixy="0" ixz="0" iyy="1e-6" iyz="0" izz="1e-6"/></inertial>
  </link>
  <link name="camera">
    <inertial><mass value="0.1"/><inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial>
  </link>
  <joint name="finger_left_joint" type="prismatic">
    <parent link="link8"/><child link="finger_left"/>
    <origin xyz="0.1 0 0"/><axis xyz="0 1 0"/>
    <limit lower="0.01" upper="0.04" effort="20" velocity="0.2"/>
  </joint>
  <joint name="finger_right_joint" type="prismatic">
    <parent link="link8"/><child link="finger_right"/>
    <origin xyz="0.1 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="0.01" upper="0.04" effort="20" velocity="0.2"/>
    <mimic joint="finger_left_joint"/>
  </joint>
  <joint name="camera_pan" type="revolute">
    <parent link="link5"/><child link="camera"/>
    <origin xyz="0.1 0 0.05"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <transmission name="finger_drive">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="finger_left_joint"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="finger_motor"/>
  </transmission>
</robot>"""
    path = variant(tmp_path, ARM8_TEXT.replace("</robot>", fingers))
    for arm in (load_arm(path), add_arm(builder=DiagramBuilder(), model_path=path)):
        assert arm.joint_names == arm8.joint_names and arm.plant.num_positions() == 8
        assert set(arm.welded_joints) == {"finger_left_joint", "finger_right_joint", "camera_pan"}
        assert arm.plant.num_actuators() == 8 and arm.plant.num_constraints() == 0
    # Kinematics are the 8-joint arm's; the fingers sit at 0.01 m (0 is outside their limits).
    plant, context = arm.plant, arm.plant.CreateDefaultContext()
    for q in regular(arm8, 5, seed=1):
        assert np.allclose(arm.tool_pose(q).GetAsMatrix4(), arm8.tool_pose(q).GetAsMatrix4(), atol=1e-12)
        plant.SetPositions(context, q)
        X_8F = plant.CalcRelativeTransform(context, plant.GetFrameByName("link8"), plant.GetFrameByName("finger_left"))
        assert np.allclose(X_8F.translation(), [0.1, 0.01, 0.0], atol=1e-12)
    # The sensor now also carries the fingers.
    assert {"finger_left", "finger_right"} <= {b.name() for b in arm.bodies_outboard_of_sensor()}


def test_errors_stay_one_line_naming_the_file(tmp_path):
    cases = {
        "not_a_tool.urdf": (ARM8_TEXT, dict(tool_frame="flange"), "no frame 'flange' for the tool"),
        "prismatic.urdf": (
            ARM8_TEXT.replace('<joint name="joint4" type="revolute">', '<joint name="joint4" type="prismatic">'),
            {},
            "joint 'joint4' is prismatic; only revolute joints are supported",
        ),
        "broken.urdf": (ARM8_TEXT.replace("</robot>", ""), {}, "XML_ERROR"),
    }
    for name, (text, kwargs, expected) in cases.items():
        path = variant(tmp_path, text, name=name)
        with pytest.raises(ArmModelError, match=re.escape(expected)) as error:
            load_arm(path, **kwargs)
        message = str(error.value)
        assert message.startswith(f"{path}: ") and "\n" not in message, message
    with pytest.raises(ArmModelError, match="model file not found"):
        load_arm(tmp_path / "missing.urdf")


def test_deep_copies_of_an_arm8_scenario_give_identical_runs():
    scenario = short(load_scenario(ROOT / "diagrams" / "arm8_push_left.yaml"), duration_s=0.15)
    a, b = simulate(scenario), simulate(copy.deepcopy(scenario))
    for key, value in a.arrays().items():
        assert np.array_equal(value, b.arrays()[key]), key


XARM = ROOT / "diagrams" / "xarm7_frontal_push.yaml"
XARM_HOLD_BOUND_RAD = 1.0e-3  # the paper arm's frontal push: 0.49 mrad


@needs_panda  # the xArm 7 comes in the same wheel, example-robot-data
def test_the_xarm_holds_its_orientation_with_its_damping_fed_forward():
    """The xArm 7's URDF damps its joints (2-10 N·m·s) and has no rotor inertia, so a servo that
    does not feed the damping forward lags every joint the self-motion moves and the tool's
    orientation drifts (3.5 mrad by 1 s, 9.6 mrad by 3 s); with `servo.damping_feedforward` (the
    shipped scenario's) it stays within 1 mrad through the push's rise and hold."""
    held = simulate(load_scenario(XARM, overrides=["duration_s=1.2"]))
    drift = simulate(load_scenario(XARM, overrides=["duration_s=1.2", "servo.damping_feedforward=false"]))
    assert held.stats["stopped_early"] is None and drift.stats["stopped_early"] is None
    held_rad, drift_rad = held.deviation()[0].max(), drift.deviation()[0].max()
    assert held_rad < XARM_HOLD_BOUND_RAD, f"the xArm's orientation deviated {held_rad * 1e3:.3f} mrad"
    assert drift_rad > 3 * held_rad, (
        f"without the damping feedforward {drift_rad * 1e3:.3f} mrad, with it {held_rad * 1e3:.3f} mrad"
    )
