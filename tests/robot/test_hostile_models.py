"""Hostile model files: each is refused with one line `<file>: <link or joint>: <field>: <reason>`
(`ArmModelError`; exit 2 from the command, with nothing written and no Drake log line before it),
or loads as exactly the arm the file describes. Never a traceback, a silently replaced inertia,
a hang or an unbounded read. Also: a kernel that the independent joints cannot parametrise."""

import copy
import logging
import os
import signal
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.tree import RotationalInertia, SpatialInertia
from pydrake.systems.framework import DiagramBuilder

from kernel_drake.kinematics.kernel_law import HoldReason, LinearKernelLaw
from kernel_drake.robot.arm import MODELS_DIR, ArmModelError, add_arm, load_arm
from kernel_drake.robot.model_file import MAX_MESH_BYTES, MAX_MODEL_BYTES
from kernel_drake.sim.builder import build_diagram
from kernel_drake.sim.scenario import ScenarioError, loads_scenario
from kernel_drake.systems.baselines import PseudoInverseNullSpaceSource

from helpers import app_command

ARM8_TEXT = (MODELS_DIR / "arm8_8dof.urdf").read_text()
PAPER_TEXT = (MODELS_DIR / "vs6354b_7dof.urdf").read_text()
DRAKE = "{http://drake.mit.edu}"


def urdf_to_sdf(urdf_text: str) -> str:
    """The same serial arm in SDFormat 1.9: link frames at their joints, joint poses in the parent
    link, inertials, cylinder visuals, limits, damping, drives and the tool frame."""
    robot = ET.fromstring(urdf_text)

    def pose(element, relative_to=None):
        origin = None if element is None else element.find("origin")
        xyz = "0 0 0" if origin is None else origin.get("xyz", "0 0 0")
        rpy = "0 0 0" if origin is None else origin.get("rpy", "0 0 0")
        attribute = f' relative_to="{relative_to}"' if relative_to else ""
        return f"<pose{attribute}>{xyz} {rpy}</pose>"

    parent_joint = {j.find("child").get("link"): j.get("name") for j in robot.findall("joint")}
    drives = {
        t.find("joint").get("name"): [
            t.find(f"actuator/{DRAKE}{tag}").get("value") for tag in ("rotor_inertia", "gear_ratio")
        ]
        for t in robot.findall("transmission")
    }
    parts = []
    for link in robot.findall("link"):
        name, inertial = link.get("name"), link.find("inertial")
        body = f'<link name="{name}">' + (pose(None, parent_joint[name]) if name in parent_joint else "")
        if inertial is not None:
            moments = "".join(f"<{k}>{v}</{k}>" for k, v in inertial.find("inertia").attrib.items())
            body += f"<inertial>{pose(inertial)}<mass>{inertial.find('mass').get('value')}</mass><inertia>{moments}</inertia></inertial>"
        for k, visual in enumerate(link.findall("visual")):
            c = visual.find("geometry/cylinder")
            if c is not None:
                body += (
                    f'<visual name="v{k}">{pose(visual)}<geometry><cylinder><radius>{c.get("radius")}</radius>'
                    f"<length>{c.get('length')}</length></cylinder></geometry></visual>"
                )
        parts.append(body + "</link>")
    for joint in robot.findall("joint"):
        name, parent = joint.get("name"), joint.find("parent").get("link")
        body = f'<joint name="{name}" type="{joint.get("type")}"><parent>{parent}</parent>'
        body += f"<child>{joint.find('child').get('link')}</child>{pose(joint, parent)}"
        if joint.get("type") == "revolute":
            limit, damping = joint.find("limit").attrib, joint.find("dynamics").get("damping")
            limits = "".join(f"<{k}>{limit[k]}</{k}>" for k in ("lower", "upper", "effort", "velocity"))
            body += f"<axis><xyz>{joint.find('axis').get('xyz')}</xyz><limit>{limits}</limit>"
            body += f"<dynamics><damping>{damping}</damping></dynamics></axis>"
            rotor, ratio = drives[name]
            body += f"<drake:rotor_inertia>{rotor}</drake:rotor_inertia><drake:gear_ratio>{ratio}</drake:gear_ratio>"
        parts.append(body + "</joint>")
    for frame in robot.findall("frame"):
        link = frame.get("link")
        parts.append(
            f'<frame name="{frame.get("name")}" attached_to="{link}"><pose relative_to="{link}">'
            f"{frame.get('xyz', '0 0 0')} {frame.get('rpy', '0 0 0')}</pose></frame>"
        )
    body = "\n".join(parts)
    return f'<?xml version="1.0"?>\n<sdf version="1.9" xmlns:drake="http://drake.mit.edu">\n<model name="{robot.get("name")}">\n{body}\n</model>\n</sdf>\n'


PAPER_SDF = urdf_to_sdf(PAPER_TEXT)


def edit(text: str, change) -> str:
    """`text` with `change(root)` applied to its XML tree."""
    root = ET.fromstring(text)
    change(root)
    return ET.tostring(root, encoding="unicode")


def named(root, tag: str, name: str):
    return next(e for e in root.iter(tag) if e.get("name") == name)


def set_attribute(tag, name, path, attribute, value):
    return lambda root: named(root, tag, name).find(path).set(attribute, value)


def set_text(tag, name, path, value):
    def change(root):
        named(root, tag, name).find(path).text = value

    return change


def add_joint(parent: str, child: str, *, sdf=False):
    xml = (
        f'<joint name="extra" type="fixed"><parent>{parent}</parent><child>{child}</child></joint>'
        if sdf
        else f'<joint name="extra" type="fixed"><parent link="{parent}"/><child link="{child}"/></joint>'
    )
    return lambda root: (root.find("model") if sdf else root).append(ET.fromstring(xml))


def write(tmp_path: Path, text: str, name: str = "arm.urdf") -> Path:
    path = tmp_path / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def refused(path: Path, *fragments, load=load_arm) -> str:
    """The one-line ArmModelError of loading `path`, which starts with the file and has `fragments`."""
    with pytest.raises(ArmModelError) as error:
        load(path)
    message = str(error.value)
    assert message.startswith(f"{path}: ") and "\n" not in message, message
    for fragment in fragments:
        assert fragment in message, (fragment, message)
    return message


# -- (a) one regression per hole --------------------------------------------------------------------

URDF_CASES = {
    "nan_origin": (set_attribute("joint", "joint3", "origin", "xyz", "0 nan 0.16"), "joint 'joint3': origin/xyz: 'nan' is not a finite number"),
    "inf_rpy": (set_attribute("joint", "joint3", "origin", "rpy", "0 inf 0"), "joint 'joint3': origin/rpy: 'inf' is not a finite number"),
    "nan_axis": (set_attribute("joint", "joint5", "axis", "xyz", "nan 0 1"), "joint 'joint5': axis/xyz: 'nan' is not"),
    "zero_axis": (set_attribute("joint", "joint5", "axis", "xyz", "0 0 0"), "joint 'joint5': axis/xyz: '0 0 0' is the zero vector"),
    "lower_above_upper": (set_attribute("joint", "joint3", "limit", "lower", "3"), "joint 'joint3': limit: lower limit 3 is above the upper limit 2.967"),
    "negative_velocity_limit": (set_attribute("joint", "joint2", "limit", "velocity", "-1"), "joint 'joint2': limit/velocity: '-1' must not be negative"),
    "child_of_two_joints": (add_joint("link2", "link5"), "joint 'extra': child: link 'link5' is already the child of joint 'joint5'"),
    "cycle": (add_joint("link8", "base_link"), "child: the joints form a cycle through links"),
    "negative_mass": (set_attribute("link", "link5", "inertial/mass", "value", "-1"), "link 'link5': inertial/mass: -1 must be positive"),
    "negative_moment": (set_attribute("link", "link5", "inertial/inertia", "iyy", "-0.01"), "link 'link5': inertial/inertia/iyy: -0.01 must not be negative"),
    "triangle_inequality": (set_attribute("link", "link5", "inertial/inertia", "ixx", "1"), "link 'link5': inertial/inertia: principal moments"),
    "nan_inertia": (set_attribute("link", "link5", "inertial/inertia", "ixy", "nan"), "link 'link5': inertial/inertia/ixy: 'nan' is not a finite number"),
    "negative_rotor_inertia": (
        lambda root: named(root, "transmission", "drive3").find(f"actuator/{DRAKE}rotor_inertia").set("value", "-1e-5"),
        "transmission 'drive3': actuator/drake:rotor_inertia: '-1e-5' must not be negative",
    ),
}  # fmt: skip

SDF_CASES = {
    "nan_pose": (set_text("joint", "joint3", "pose", "0 0 nan 0 0 0"), "joint 'joint3': pose: 'nan' is not a finite number"),
    "zero_axis": (set_text("joint", "joint4", "axis/xyz", "0 0 0"), "joint 'joint4': axis/xyz: '0 0 0' is the zero vector"),
    "lower_above_upper": (set_text("joint", "joint2", "axis/limit/lower", "3"), "joint 'joint2': axis/limit: lower limit 3 is above"),
    "negative_mass": (set_text("link", "link5", "inertial/mass", "-1"), "link 'link5': inertial/mass: -1 must be positive"),
    "empty_mass": (set_text("link", "link5", "inertial/mass", ""), "link 'link5': inertial/mass: '' is not 1 number"),
    "triangle_inequality": (set_text("link", "link4", "inertial/inertia/ixx", "1"), "link 'link4': inertial/inertia: principal moments"),
    "nan_inertia": (set_text("link", "link4", "inertial/inertia/izz", "nan"), "link 'link4': inertial/inertia/izz: 'nan' is not"),
    "child_of_two_joints": (add_joint("link2", "link5", sdf=True), "joint 'extra': child: link 'link5' is already the child"),
    "cycle": (add_joint("link7", "base_link", sdf=True), "the joints form a cycle"),
}  # fmt: skip


@pytest.mark.parametrize("case", URDF_CASES, ids=str)
def test_a_hostile_urdf_is_one_line_naming_the_link_and_the_field(tmp_path, case):
    change, expected = URDF_CASES[case]
    refused(write(tmp_path, edit(ARM8_TEXT, change)), expected)


@pytest.mark.parametrize("case", SDF_CASES, ids=str)
def test_a_hostile_sdformat_model_is_one_line_naming_the_link_and_the_field(tmp_path, case):
    change, expected = SDF_CASES[case]
    refused(write(tmp_path, edit(PAPER_SDF, change), "arm.sdf"), expected)


def test_the_sdformat_model_of_the_tests_is_the_paper_arm(tmp_path):
    urdf, sdf = load_arm(), load_arm(write(tmp_path, PAPER_SDF, "arm.sdf"))
    assert sdf.joint_names == urdf.joint_names and sdf.sensor_joint is not None
    assert np.array_equal(sdf.effort_limit_Nm, urdf.effort_limit_Nm)
    for q in ([0.0, 0.35, 0.7, 0.4, -1.2, 0.65, 0.3], [0.3, -0.2, 0.5, 1.0, 0.4, -0.6, 0.2]):
        for arm in (urdf, sdf):
            arm.plant.SetPositions(arm.context, q)
        assert np.allclose(sdf.tool_pose(q).GetAsMatrix4(), urdf.tool_pose(q).GetAsMatrix4(), atol=1e-12)
        assert np.allclose(sdf.plant.CalcMassMatrix(sdf.context), urdf.plant.CalcMassMatrix(urdf.context), atol=1e-12)


def test_a_fifo_a_directory_and_an_oversized_sparse_file_are_refused_before_reading(tmp_path):
    fifo = tmp_path / "fifo.urdf"
    os.mkfifo(fifo)  # opening it would block: it is refused by stat, unopened
    refused(fifo, "not a regular file")
    (tmp_path / "folder.urdf").mkdir()
    refused(tmp_path / "folder.urdf", "not a regular file")
    sparse = tmp_path / "sparse.urdf"
    with sparse.open("wb") as file:
        file.truncate(MAX_MODEL_BYTES + 1)  # no disk used; reading it would allocate it all
    refused(sparse, f"{MAX_MODEL_BYTES + 1} bytes, over the limit of {MAX_MODEL_BYTES} bytes")


BILLION_LAUGHS = """<?xml version="1.0"?>
<!DOCTYPE robot [<!ENTITY a "aaaaaaaaaa"><!ENTITY b "&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;">
 <!ENTITY c "&b;&b;&b;&b;&b;&b;&b;&b;&b;&b;"><!ENTITY d "&c;&c;&c;&c;&c;&c;&c;&c;&c;&c;">
 <!ENTITY e "&d;&d;&d;&d;&d;&d;&d;&d;&d;&d;"><!ENTITY f "&e;&e;&e;&e;&e;&e;&e;&e;&e;&e;">
 <!ENTITY g "&f;&f;&f;&f;&f;&f;&f;&f;&f;&f;"><!ENTITY h "&g;&g;&g;&g;&g;&g;&g;&g;&g;&g;">]>
<robot name="bomb"><link name="&h;"/></robot>
"""


def test_xml_tricks_are_refused(tmp_path):
    refused(write(tmp_path, BILLION_LAUGHS, "bomb.urdf"), "<!DOCTYPE> or <!ENTITY> declaration is not accepted")
    cases = {
        "latin1.urdf": (ARM8_TEXT.replace("base_link", "b\xe4se_link").encode("latin-1"), "not UTF-8"),
        "utf16.urdf": (ARM8_TEXT.replace('encoding="UTF-8"', "").encode("utf-16"), "not UTF-8"),
        "rebound.urdf": (ARM8_TEXT.replace('xmlns:drake="http://drake.mit.edu"', 'xmlns:drake="urn:x"').encode(), "namespace prefix 'drake'"),
        "default_ns.urdf": (ARM8_TEXT.replace("<robot ", '<robot xmlns="urn:x" ').encode(), "default namespace"),
        "mujoco.xml": (b'<mujoco model="m"><worldbody/></mujoco>', "root element 'mujoco'"),
        "include.sdf": (PAPER_SDF.replace("</model>", "<include><uri>other.sdf</uri></include></model>").encode(), "include: not supported"),
    }  # fmt: skip
    for name, (data, expected) in cases.items():
        (tmp_path / name).write_bytes(data)
        refused(tmp_path / name, expected)


def with_mesh(filename: str) -> str:
    visual = f'<visual><geometry><mesh filename="{filename}"/></geometry></visual>'
    return ARM8_TEXT.replace('<link name="link5">', f'<link name="link5">{visual}')


def test_a_visual_mesh_that_is_a_fifo_or_too_large_is_refused_naming_the_link(tmp_path):
    (tmp_path / "meshes").mkdir()
    os.mkfifo(tmp_path / "meshes" / "endless.obj")
    with (tmp_path / "meshes" / "huge.obj").open("wb") as file:
        file.truncate(MAX_MESH_BYTES + 1)
    os.mkfifo(tmp_path / "meshes" / "endless.mtl")
    (tmp_path / "meshes" / "tet.obj").write_text("mtllib endless.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    fifo, huge, mtl = (tmp_path / "meshes" / name for name in ("endless.obj", "huge.obj", "endless.mtl"))
    for name, load in (
        ("arm.urdf", load_arm),
        ("arm_sg.urdf", lambda p: add_arm(builder=DiagramBuilder(), model_path=p)),
    ):
        path = write(tmp_path, with_mesh("meshes/endless.obj"), name)
        refused(path, f"link 'link5': visual/geometry/mesh: {fifo.resolve()}: not a regular file", load=load)
    refused(
        write(tmp_path, with_mesh("meshes/huge.obj")), f"{huge.resolve()}: {MAX_MESH_BYTES + 1} bytes, over the limit"
    )
    refused(write(tmp_path, with_mesh(f"file://{tmp_path}/meshes/tet.obj")), f"{mtl}: not a regular file")
    # A missing mesh is Drake's to report, in one line; load_arm (no SceneGraph) never reads visuals.
    path = write(tmp_path, with_mesh("meshes/missing.obj"))
    assert load_arm(path).n == 8
    refused(path, "which does not exist", load=lambda p: add_arm(builder=DiagramBuilder(), model_path=p))


def test_a_loop_through_an_sdformat_frame_ends_in_the_bounded_chain_walk(tmp_path):
    """A joint whose parent is a frame is Drake's to resolve; the loop it closes used to make the
    walk from the tool to the world run forever."""

    def change(root):
        model = root.find("model")
        model.append(ET.fromstring('<frame name="F" attached_to="link7"><pose>0 0 0 0 0 0</pose></frame>'))
        model.append(
            ET.fromstring('<joint name="extra" type="fixed"><parent>F</parent><child>base_link</child></joint>')
        )

    path = write(tmp_path, edit(PAPER_SDF, change), "arm.sdf")
    refused(path, "cannot tell the base body")
    refused(path, "the joints form a loop, not a tree", load=lambda p: load_within_10_s(p, base_frame="link1"))


# -- Drake's log ------------------------------------------------------------------------------------


class Records(logging.Handler):
    def __init__(self):
        super().__init__()
        self.records = []

    def emit(self, record):
        self.records.append(record)


def test_drakes_log_is_dropped_when_loading_fails_and_passed_on_when_it_succeeds(tmp_path):
    logger, records = logging.getLogger("drake"), Records()
    handlers, propagate = list(logger.handlers), logger.propagate
    logger.addHandler(records)
    try:
        # A 7-number pose without quaternions passes our checks; libsdformat logs an ERROR, then fails.
        seven = edit(PAPER_SDF, set_text("joint", "joint3", "pose", "0 0 0.255 0 0 0 1"))
        refused(write(tmp_path, seven, "arm.sdf"), "arm.sdf:", "Error reading element <pose>")
        assert records.records == [], [r.getMessage() for r in records.records]
        # A mechanical reduction Drake ignores: its warning arrives once the arm is loaded, naming the file.
        text = ARM8_TEXT.replace(
            '<actuator name="motor1">', '<actuator name="motor1"><mechanicalReduction>2</mechanicalReduction>'
        )
        assert load_arm(write(tmp_path, text)).n == 8
        warnings = [r.getMessage() for r in records.records if r.levelno >= logging.WARNING]
        assert len(warnings) == 1 and warnings[0].startswith("arm.urdf:") and "mechanicalReduction" in warnings[0]
    finally:
        logger.removeHandler(records)
    assert logger.handlers == handlers and logger.propagate == propagate


@pytest.mark.parametrize("file_type", ["urdf", "sdf"])
def test_a_massless_base_welded_to_the_world_with_an_inertia_loads_with_one_warning_line(tmp_path, file_type):
    """Mass 0 and a non-zero inertia on the base (how models for other simulators mark a fixed base):
    harmless, it cannot move; one warning line, none of Drake's, and the arm's dynamics unchanged.
    The same on a moving link is still refused."""
    if file_type == "urdf":
        text, name = edit(PAPER_TEXT, set_attribute("link", "base_link", "inertial/mass", "value", "0")), "arm.urdf"
        moving = edit(PAPER_TEXT, set_attribute("link", "link5", "inertial/mass", "value", "0"))
    else:
        text, name = edit(PAPER_SDF, set_text("link", "base_link", "inertial/mass", "0")), "arm.sdf"
        moving = edit(PAPER_SDF, set_text("link", "link5", "inertial/mass", "0"))
    logger, records = logging.getLogger(), Records()
    logger.addHandler(records)
    try:
        arm = load_arm(write(tmp_path, text, name))
    finally:
        logger.removeHandler(records)
    lines = [r.getMessage() for r in records.records if r.levelno >= logging.WARNING]
    assert len(lines) == 1 and "link 'base_link': mass 0 with a non-zero inertia, welded to the world" in lines[0], (
        lines
    )
    assert "\n" not in lines[0] and lines[0].startswith(str(tmp_path / name))
    paper = load_arm()
    q = np.linspace(-0.5, 0.5, 7)
    M, M_paper = (a.plant.CreateDefaultContext() for a in (arm, paper))
    arm.plant.SetPositions(M, q)
    paper.plant.SetPositions(M_paper, q)
    assert np.allclose(arm.plant.CalcMassMatrix(M), paper.plant.CalcMassMatrix(M_paper), rtol=1e-12, atol=1e-12)
    refused(
        write(tmp_path, moving, "moving." + file_type), "link 'link5': inertial/mass: 0 is zero with a non-zero inertia"
    )


# -- through the script -----------------------------------------------------------------------------


def test_hostile_models_exit_2_from_run_scenario_with_one_line_and_nothing_written(tmp_path):
    models = {
        "nan_origin": write(tmp_path, edit(ARM8_TEXT, URDF_CASES["nan_origin"][0]), "nan_origin.urdf"),
        "lower_above_upper": write(tmp_path, edit(ARM8_TEXT, URDF_CASES["lower_above_upper"][0]), "limits.urdf"),
        "triangle": write(tmp_path, edit(PAPER_SDF, SDF_CASES["triangle_inequality"][0]), "triangle.sdf"),
        "nan_inertia": write(tmp_path, edit(PAPER_SDF, SDF_CASES["nan_inertia"][0]), "nan_inertia.sdf"),
        "seven_pose": write(tmp_path, edit(PAPER_SDF, set_text("joint", "joint3", "pose", "0 0 0.255 0 0 0 1")), "seven.sdf"),
        "cycle": write(tmp_path, edit(ARM8_TEXT, URDF_CASES["cycle"][0]), "cycle.urdf"),
        "fifo": tmp_path / "fifo.urdf",
    }  # fmt: skip
    os.mkfifo(models["fifo"])
    scenarios = {
        name: write(tmp_path, f"arm: {{model: {path}}}\nduration_s: 0.05\n", f"{name}.yaml")
        for name, path in models.items()
    }
    scenarios.update(singular_kernel_scenarios(tmp_path))
    runs = {
        name: subprocess.Popen(
            [*app_command("run_scenario"), str(path), "--out", str(tmp_path / f"out_{name}")],
            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
        )
        for name, path in scenarios.items()
    }  # fmt: skip
    for name, run in runs.items():
        _, stderr = run.communicate(timeout=120)
        lines = stderr.strip().splitlines()
        assert run.returncode == 2, (name, stderr)
        assert len(lines) == 1 and lines[0].startswith(f"kernel-drake run: {scenarios[name]}: "), (name, stderr)
        assert "Traceback" not in stderr and "WARNING" not in stderr and "ERROR:drake" not in stderr, stderr
        assert not (tmp_path / f"out_{name}").exists(), name
        if name in models:
            assert f"arm.model: {models[name]}: " in lines[0], lines[0]
        else:
            assert "kernel.independent_joints" in lines[0], lines[0]


# -- a kernel the independent joints cannot parametrise ----------------------------------------------

# Configurations where the independent joints' block of the null-space projector is exactly
# singular (numpy raised LinAlgError there), and one where joint 1 does not move along the kernel
# at all (joints 4 and 6 coaxial: the kernel is their counter-rotation).
SINGULAR_KERNELS = {
    "paper_joint2": ("", [1.5707963267948966, 0.0, 0.5, 0.0, 0.5, 1.5707963267948966, -0.5], ["joint2"]),
    "paper_joint1_coaxial_wrist": ("", [0.0, 0.35, 0.7, 0.4, 0.0, 0.65, 0.3], ["joint1"]),
    "arm8_joints_1_2": (str(MODELS_DIR / "arm8_8dof.urdf"), [0.5, -0.5, 0.5, 0.5, 0.0, -0.5, 0.0, 0.5], ["joint1", "joint2"]),
}  # fmt: skip


def singular_kernel_text(model, q0, independent) -> str:
    rates = [0.2] * len(independent)
    return f"arm: {{model: '{model}', q0_rad: {q0}}}\nduration_s: 0.05\nkernel: {{independent_joints: {independent}, rate_rad_per_s: {rates}, method: pseudoinverse}}\n"


def singular_kernel_scenarios(tmp_path) -> dict:
    return {
        name: write(tmp_path, singular_kernel_text(*case), f"{name}.yaml") for name, case in SINGULAR_KERNELS.items()
    }


@pytest.mark.parametrize("case", SINGULAR_KERNELS, ids=str)
def test_independent_joints_that_cannot_parametrise_the_kernel_are_one_line_at_the_start(case):
    with pytest.raises(ScenarioError) as error:
        build_diagram(loads_scenario(singular_kernel_text(*SINGULAR_KERNELS[case])))
    message = str(error.value)
    assert "kernel.independent_joints" in message and "cannot parametrise the kernel" in message and "\n" not in message


def test_a_singular_kernel_met_during_a_run_holds_the_pseudo_inverse_self_motion():
    arm, q0 = load_arm(), [0.0, 0.35, 0.7, 0.4, -1.2, 0.65, 0.3]
    for _, q, independent in list(SINGULAR_KERNELS.values())[:2]:
        law = LinearKernelLaw(arm, [arm.joint_index(j) for j in independent], [0.2], min_singular_value=0.01)
        source = PseudoInverseNullSpaceSource(law, q0=q0, period_s=0.001, task_gain_per_s=20.0)  # fine at q0
        qdot, D, _, status = source._rates(np.array(q))  # the rates of a step at q: held, not LinAlgError
        assert status == HoldReason.SINGULAR and not qdot.any() and not D.any()


# -- (b) property: any mutation of a shipped model loads as the file says, or is one line -------------

NUMERIC_ATTRIBUTES = {
    "xyz",
    "rpy",
    "lower",
    "upper",
    "effort",
    "velocity",
    "value",
    "damping",
    "radius",
    "length",
    "rgba",
}
NUMERIC_ATTRIBUTES |= {"ixx", "ixy", "ixz", "iyy", "iyz", "izz"}


def _targets(text: str, sdf: bool) -> list:
    """(element index, attribute or "" for the text) of every number in the model."""
    found = []
    for i, element in enumerate(ET.fromstring(text).iter()):
        if sdf and element.text and not len(element) and all(_is_number(t) for t in element.text.split()):
            found.append((i, ""))
        found += [(i, name) for name in element.attrib if not sdf and name in NUMERIC_ATTRIBUTES]
    return found


def _is_number(token: str) -> bool:
    try:
        float(token)
    except ValueError:
        return False
    return True


TARGETS = {False: _targets(ARM8_TEXT, False), True: _targets(PAPER_SDF, True)}
HOSTILE = [
    "nan",
    "inf",
    "-inf",
    "1e308",
    "-1e308",
    "0",
    "-1",
    "",
    "abc",
    "1 2",
    "0 0 0",
    "nan 0 0",
    "9" * 400,
    "1 " * 5000,
]
ODD = [
    "1e-320",
    "1e-12",
    "0.5",
    "-0.5",
    "3",
    "1e6",
    "1e9",
    "0 0 1",
    "1 1 1",
    "0 0 0 0 0 0",
    "-0",
    "+2.",
    ".5",
]  # some load


def _numeric(sdf: bool, target: int, value: str):
    index, attribute = TARGETS[sdf][target % len(TARGETS[sdf])]

    def change(root):
        elements = list(root.iter())  # after a structural mutation: some element, still hostile
        element = elements[index % len(elements)]
        if attribute:
            element.set(attribute, value)
        else:
            element.text = value

    return change


def _structural(sdf: bool, kind: str, k: int):
    def change(root):
        model = root.find("model") if sdf else root
        joints, links = model.findall("joint"), model.findall("link")
        if kind == "drop_parent":
            joint = joints[k % len(joints)]
            for parent in joint.findall("parent"):
                joint.remove(parent)
        elif kind == "duplicate_child":
            duplicate = copy.deepcopy(joints[k % len(joints)])  # its child, from another parent
            duplicate.set("name", "duplicate")
            for parent in duplicate.findall("parent"):
                other = links[(k + 3) % len(links)].get("name")
                if sdf:
                    parent.text = other
                else:
                    parent.set("link", other)
            model.append(duplicate)
        elif kind == "remove_inertial":
            link = links[k % len(links)]
            for inertial in link.findall("inertial"):
                link.remove(inertial)
        elif kind == "remove_link":
            model.remove(links[k % len(links)])

    return change


def mutations(sdf: bool):
    values = st.one_of(st.sampled_from(HOSTILE), st.sampled_from(ODD))
    numeric = st.builds(_numeric, st.just(sdf), st.integers(0, 10_000), values)
    kinds = st.sampled_from(["drop_parent", "duplicate_child", "remove_inertial", "remove_link"])
    structural = st.builds(_structural, st.just(sdf), kinds, st.integers(0, 20))
    return st.lists(st.one_of(numeric, numeric, numeric, structural), min_size=1, max_size=2)


def _file_inertia(link, sdf: bool):
    """(mass, SpatialInertia about the link origin) that the file gives a link, with the format's defaults."""
    inertial = link.find("inertial")
    if sdf:
        pose = [float(v) for v in (inertial.findtext("pose") or "0 0 0 0 0 0").split()]
        xyz, rpy = pose[:3], pose[3:]
        mass = float(inertial.findtext("mass", "1"))
        moments = {
            k: float(inertial.findtext(f"inertia/{k}", "1" if k in ("ixx", "iyy", "izz") else "0")) for k in MOMENTS
        }
    else:
        origin = inertial.find("origin")
        xyz = [float(v) for v in (origin.get("xyz", "0 0 0") if origin is not None else "0 0 0").split()]
        rpy = [float(v) for v in (origin.get("rpy", "0 0 0") if origin is not None else "0 0 0").split()]
        mass = float(inertial.find("mass").get("value"))
        moments = {k: float(v) for k, v in inertial.find("inertia").attrib.items()}
    I_Bcm_I = RotationalInertia(*(moments[k] for k in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")))
    I_Bcm_B = I_Bcm_I.ReExpress(RigidTransform(RollPitchYaw(rpy), xyz).rotation())
    return mass, (SpatialInertia.MakeFromCentralInertia(mass, xyz, I_Bcm_B) if mass > 0 else None)


MOMENTS = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")


def _assert_as_in_the_file(arm, text, sdf: bool):
    """Every link's mass and spatial inertia as the file gives them; the plant's kinematics and
    mass matrix finite."""
    root = ET.fromstring(text)
    for link in (root.find("model") if sdf else root).findall("link"):
        if link.find("inertial") is None:
            continue
        body = arm.plant.GetBodyByName(link.get("name"), arm.model_instance)
        mass, spatial = _file_inertia(link, sdf)
        assert body.default_mass() == mass, link.get("name")
        if spatial is not None:
            expected, actual = spatial.CopyToFullMatrix6(), body.default_spatial_inertia().CopyToFullMatrix6()
            assert np.allclose(actual, expected, rtol=1e-9, atol=1e-12 * np.abs(expected).max()), link.get("name")
    q = np.clip(np.zeros(arm.n), arm.q_lower_rad, arm.q_upper_rad)
    arm.plant.SetPositions(arm.context, q)
    assert np.isfinite(arm.plant.CalcMassMatrix(arm.context)).all()
    assert np.isfinite(arm.tool_pose(q).GetAsMatrix4()).all()


class _TookTooLong(Exception):
    pass


def _alarm(signum, frame):
    raise _TookTooLong()


HANG_S = 120.0  # a load that takes longer has hung


def load_within_10_s(path: Path, **kwargs):
    """load_arm(path), failing the test if it hangs (cut after HANG_S; a guard against a hang, not
    a judgement of speed: CI machines are shared)."""
    previous = signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, HANG_S)
    try:
        return load_arm(path, **kwargs)
    except _TookTooLong:
        pytest.fail(f"loading {path} hung (more than {HANG_S:g} s)")
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, previous)


def check_mutated(tmp_path_factory, text: str, changes, *, sdf: bool) -> None:
    for change in changes:
        text = edit(text, change)
    path = write(tmp_path_factory.mktemp("mutated"), text, "arm.sdf" if sdf else "arm.urdf")
    try:
        arm = load_within_10_s(path)
    except ArmModelError as error:
        message = str(error)
        assert message.startswith(f"{path}: ") and "\n" not in message and len(message) < 500, message
        return
    _assert_as_in_the_file(arm, text, sdf)


SEEDED = settings(deadline=None, derandomize=True, database=None, suppress_health_check=[HealthCheck.too_slow])


@settings(SEEDED, max_examples=300)
@given(changes=mutations(sdf=False))
def test_any_mutated_urdf_loads_as_the_file_says_or_is_one_line(tmp_path_factory, changes):
    check_mutated(tmp_path_factory, ARM8_TEXT, changes, sdf=False)


@settings(SEEDED, max_examples=150)
@given(changes=mutations(sdf=True))
def test_any_mutated_sdformat_model_loads_as_the_file_says_or_is_one_line(tmp_path_factory, changes):
    check_mutated(tmp_path_factory, PAPER_SDF, changes, sdf=True)
