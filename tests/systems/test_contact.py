"""The contact world: Drake's point contact against its closed-form law, the `contact:` and `plant:`
sections (off by default, checked as one error line), the bodies in the arm's plant and SceneGraph."""

import math

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.multibody.tree import SpatialInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from kernel_drake.robot.arm import PAPER_START_Q_RAD, load_arm
from kernel_drake.sim.builder import build_diagram
from kernel_drake.sim.scenario import ScenarioError, as_dict, load_scenario, loads_scenario
from kernel_drake.systems.contact import (
    ContactBody,
    ContactConfig,
    ContactMaterial,
    ToolContactWrench,
    ToolTip,
    add_contact_world,
    combined_point_stiffness_N_per_m,
)
from tests.helpers import DIAGRAMS

G = 9.81
RADIUS_M = 0.005


def _press_ball(force_N: float, approximation: str, plate_stiffness_N_per_m: float):
    """A free ball (the tip sphere of `add_contact_world` on its body) resting on a compliant plate
    under its weight force_N, on Drake's discrete plant; after 1 s: (penetration m, contact force on
    the ball in W from ContactResults through ToolContactWrench's sum, the stiffness k of the pair)."""
    builder = DiagramBuilder()
    config = MultibodyPlantConfig(time_step=1e-3, discrete_contact_approximation=approximation, contact_model="point")
    plant, _ = AddMultibodyPlant(config, builder)
    ball = plant.AddRigidBody("ball", SpatialInertia.SolidSphereWithMass(force_N / G, RADIUS_M))
    plate = ContactMaterial(point_stiffness_N_per_m=plate_stiffness_N_per_m, hunt_crossley_dissipation_s_per_m=10.0)
    world = ContactConfig(
        bodies=[ContactBody(name="plate", size_m=[0.2, 0.2, 0.02], xyz_m=[0, 0, -0.01], material=plate)],
        tool_tip=ToolTip(radius_m=RADIUS_M),
    )
    add_contact_world(plant, ball.body_frame(), world)
    plant.Finalize()
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    plant.SetFreeBodyPose(context, ball, RigidTransform([0.0, 0.0, RADIUS_M]))  # touching, at rest
    simulator.AdvanceTo(1.0)
    assert abs(plant.GetVelocities(context)[5]) < 1e-6, "the ball has not come to rest"
    penetration_m = RADIUS_M - plant.EvalBodyPoseInWorld(context, ball).translation()[2]
    results = plant.get_contact_results_output_port().Eval(context)
    forces = [
        results.point_pair_contact_info(i).contact_force()
        * (1 if results.point_pair_contact_info(i).bodyB_index() == ball.index() else -1)
        for i in range(results.num_point_pair_contacts())
    ]
    k = combined_point_stiffness_N_per_m(world.bodies[0].material, world.tool_tip.material)
    return penetration_m, np.sum(forces, axis=0), k


@pytest.mark.parametrize("approximation", ["sap", "lagged"])
@pytest.mark.parametrize("force_N", [5.0, 20.0, 40.0])
def test_point_contact_force_is_stiffness_times_penetration(approximation, force_N):
    """At rest, Drake's point contact (SAP's Kelvin–Voigt law and the lagged approximation's
    Hunt–Crossley law alike) gives f = k·x, k the two sides in series: within 5 % (measured: 1e-6)."""
    x, f_W, k = _press_ball(force_N, approximation, 1e5)
    assert np.allclose(f_W, [0, 0, force_N], rtol=1e-3, atol=1e-3), f"equilibrium: {f_W}"
    assert x > 0
    law_N = k * x
    assert abs(law_N / f_W[2] - 1) <= 0.05, f"{approximation}: k·x = {law_N:.4f} N, contact {f_W[2]:.4f} N"
    assert abs(law_N / f_W[2] - 1) <= 1e-4, "tighter than the goal: the law is Drake's, exactly"


def test_combined_stiffness_is_in_series():
    a, b = ContactMaterial(point_stiffness_N_per_m=1e5), ContactMaterial(point_stiffness_N_per_m=4e5)
    assert math.isclose(combined_point_stiffness_N_per_m(a, b), 8e4)


def plate_yaml(standoff_m: float = 0.002, thickness_m: float = 0.01, stiffness: str = "1.0e5") -> str:
    """A plate across the tool's x axis, `standoff_m` in front of the tip at the paper's start."""
    X = load_arm().tool_pose(PAPER_START_Q_RAD)
    a_W = X.rotation().matrix()[:, 0]
    rpy = np.degrees(RollPitchYaw(RotationMatrix.MakeFromOneVector(-a_W, 2)).vector())
    centre = X.translation() + (RADIUS_M + standoff_m + thickness_m / 2) * a_W
    return f"""
duration_s: 0.1
plant: {{time_step: 0.001, discrete_contact_approximation: sap, contact_model: point}}
contact:
  bodies:
    - name: plate
      size_m: [0.1, 0.1, {thickness_m}]
      xyz_m: [{", ".join(f"{v:.9f}" for v in centre)}]
      rpy_deg: [{", ".join(f"{v:.9f}" for v in rpy)}]
      material: {{point_stiffness_N_per_m: {stiffness}}}
"""


def test_contact_world_joins_the_arms_plant_and_scene_graph():
    scenario = loads_scenario(plate_yaml())
    diagram, handles = build_diagram(scenario)
    plant = handles.plant
    assert plant.time_step() == 0.001
    assert plant.get_discrete_contact_approximation().name == "kSap"
    assert plant.num_positions() == handles.arm.n, "the bodies are welded: no degree of freedom added"
    inspector = handles.arm.scene_graph.model_inspector()
    names = {inspector.GetName(g) for g in inspector.GetAllGeometryIds()}
    assert {"plate", "tool_tip"} <= {n.split("::")[-1] for n in names}, names
    assert isinstance(diagram.GetSubsystemByName("contact_truth"), ToolContactWrench)
    assert "contact_force_W" in handles.loggers and "contact_wrench_S" in handles.loggers


def test_paper_scenario_is_unchanged():
    """No contact, the continuous plant: the paper's scenario and its summary as without the sections."""
    scenario = load_scenario(DIAGRAMS / "paper_frontal_push.yaml")
    assert not scenario.contact.enabled and scenario.plant.time_step == 0.0
    summary = as_dict(scenario)
    assert "contact" not in summary and "plant" not in summary
    _, handles = build_diagram(scenario)
    assert handles.plant.time_step() == 0.0 and handles.plant.num_collision_geometries() == 0
    assert "contact_force_W" not in handles.loggers


@pytest.mark.parametrize(
    ("text", "field", "reason"),
    [
        (plate_yaml(stiffness="-1.0e5"), "contact.bodies[0].material.point_stiffness_N_per_m", "must be positive"),
        (plate_yaml(stiffness=".nan"), "contact.bodies[0].material.point_stiffness_N_per_m", "must be finite"),
        (plate_yaml().replace("size_m: [0.1, 0.1,", "size_m: [-0.1, 0.1,"), "contact.bodies[0].size_m", "each side"),
        (plate_yaml() + "  tool_tip: {radius_m: 0.0}\n", "contact.tool_tip.radius_m", "must be positive"),
        (plate_yaml().replace("sap,", "sapp,"), "plant.discrete_contact_approximation", "did you mean 'sap'"),
        (plate_yaml().replace("time_step: 0.001", "time_step: -0.001"), "plant.time_step", "must not be negative"),
        (plate_yaml().replace("material: {", "material: {stiffnes: 1, "), "contact.bodies[0]", "unknown field"),
        (
            plate_yaml().replace("material: {", "material: {static_friction: 0.2, "),
            "contact.bodies[0].material.dynamic_friction",
            "must not exceed static_friction",
        ),
    ],
)
def test_bad_contact_or_plant_section_is_one_error_line(text, field, reason):
    with pytest.raises(ScenarioError) as caught:
        loads_scenario(text, source="contact.yaml")
    message = str(caught.value)
    assert "\n" not in message and message.startswith(f"contact.yaml: {field}"), message
    assert reason in message, message


@pytest.mark.parametrize(
    ("yaml_text", "reason"),
    [
        (
            "duration_s: 0.1\ncontact: {bodies: [{name: floor, size_m: [1, 1, 0.1], xyz_m: [0, 0, 0]}]}",
            "holds the arm's base",
        ),
        (plate_yaml(standoff_m=-0.001), "starts 1 mm inside 'plate'"),
    ],
)
def test_body_against_the_arm_is_one_error_line(yaml_text, reason):
    """What only the arm can check: a body holding the base, the tip starting inside a body."""
    scenario = loads_scenario(yaml_text, source="contact.yaml")
    with pytest.raises(ScenarioError) as caught:
        build_diagram(scenario)
    message = str(caught.value)
    assert "\n" not in message and message.startswith("contact.yaml: contact.bodies[0]"), message
    assert reason in message, message
