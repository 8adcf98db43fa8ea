"""The base-to-tool chain of a model: finding it, welding what is off it, one actuator per joint.

Used by `kernel_drake.robot.arm` on the plant it builds (before and after `Finalize`):

* `path_to_world`: the joints from the tool body to the world;
* `weld_side_joints`: every movable joint off that path (gripper fingers, a camera pan) welded
  at its default position, clamped into its limits; their actuators and the model's coupler
  constraints (URDF `<mimic>`) removed;
* `ensure_actuators`: one `JointActuator` per chain joint, in chain order (the servo's torque
  vector is in joint order), added from the file's effort limit where the model has none;
* `revolute_chain`, `check_inertias`, `check_actuators`: the checks after `Finalize`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Frame, PrismaticJoint, RevoluteJoint

from kernel_drake.robot.model_file import ArmModelError, ModelFile


def outboard_bodies(plant: MultibodyPlant, body_index) -> set:
    """`body_index` and every body beyond it in the tree (away from the world)."""
    children = {}
    for j in plant.GetJointIndices():
        joint = plant.get_joint(j)
        children.setdefault(joint.parent_body().index(), []).append(joint.child_body().index())
    found, stack = set(), [body_index]
    while stack:
        b = stack.pop()
        if b not in found:
            found.add(b)
            stack.extend(children.get(b, []))
    return found


def path_to_world(plant: MultibodyPlant, path: Path, tool: Frame) -> list:
    """The joints from the tool body to the world (tool first): the base-to-tool path."""
    joint_by_child = {}
    for j in plant.GetJointIndices():
        joint = plant.get_joint(j)
        joint_by_child[joint.child_body().index()] = joint
    joints, body, visited = [], tool.body().index(), set()
    while body != plant.world_body().index():
        joint = joint_by_child.get(body)
        if joint is None:
            raise ArmModelError(f"{path}: the tool body is not connected to the world")
        if body in visited:  # a closed chain: the walk would never reach the world
            raise ArmModelError(f"{path}: joint {joint.name()!r}: the joints form a loop, not a tree")
        visited.add(body)
        joints.append(joint)
        body = joint.parent_body().index()
    return joints


def _default_pose(joint) -> RigidTransform | None:
    """X_FM of a one-degree-of-freedom joint at its default position, clamped into its limits."""
    q = float(np.clip(joint.default_positions()[0], joint.position_lower_limits()[0], joint.position_upper_limits()[0]))
    if isinstance(joint, RevoluteJoint):
        return RigidTransform(AngleAxis(q, joint.revolute_axis()), np.zeros(3))
    if isinstance(joint, PrismaticJoint):
        return RigidTransform(q * joint.translation_axis())
    return None


def weld_side_joints(plant: MultibodyPlant, instance, path: Path, on_path: set) -> tuple[str, ...]:
    """Weld every movable joint of the model that is not on the base-to-tool path."""
    side = [
        plant.get_joint(j)
        for j in plant.GetJointIndices(instance)
        if plant.get_joint(j).num_velocities() > 0 and j not in on_path
    ]
    if not side:
        return ()
    for joint in side:
        if _default_pose(joint) is None:
            raise ArmModelError(
                f"{path}: joint {joint.name()!r} ({joint.type_name()}) is off the base-to-tool chain; "
                f"only revolute and prismatic side joints can be welded"
            )
    # Couplers (URDF <mimic>) tie side joints together; a welded joint cannot keep one.
    for constraint in plant.GetConstraintIds():
        plant.RemoveConstraint(constraint)
    side_indices = {joint.index() for joint in side}
    for actuator in _actuators(plant, instance):
        if actuator.joint().index() in side_indices:
            plant.RemoveJointActuator(actuator)
    welded = []
    for joint in side:
        name, X_FM = joint.name(), _default_pose(joint)
        frame_F, frame_M = joint.frame_on_parent().index(), joint.frame_on_child().index()
        plant.RemoveJoint(joint)
        plant.WeldFrames(plant.get_frame(frame_F), plant.get_frame(frame_M), X_FM)
        welded.append(name)
    return tuple(welded)


def _actuators(plant: MultibodyPlant, instance) -> list:
    """The model's actuators, in index order (before Finalize, where the per-instance query is empty)."""
    actuators = [plant.get_joint_actuator(a) for a in plant.GetJointActuatorIndices()]
    return [a for a in actuators if a.model_instance() == instance]


def ensure_actuators(
    plant: MultibodyPlant, instance, path: Path, chain, model: ModelFile, default_effort_limit_Nm: float | None
) -> tuple[str, ...]:
    """One actuator per chain joint, in chain order (the plant's actuation input order)."""
    by_joint = {actuator.joint().index(): actuator for actuator in _actuators(plant, instance)}
    present = [by_joint[j.index()].index() for j in chain if j.index() in by_joint]
    if len(present) == len(chain) and present == sorted(present):
        return ()
    # Record the existing chain actuators, remove them, add all back in chain order.
    kept = {}
    for joint in chain:
        actuator = by_joint.get(joint.index())
        if actuator is not None:
            gains = actuator.get_controller_gains() if actuator.has_controller() else None
            kept[joint.index()] = (
                actuator.name(),
                actuator.effort_limit(),
                actuator.default_rotor_inertia(),
                actuator.default_gear_ratio(),
                gains,
            )
            plant.RemoveJointActuator(actuator)
    added = []
    for joint in chain:
        if joint.index() in kept:
            name, effort, rotor, ratio, gains = kept[joint.index()]
        else:
            effort = model.effort_limits.get(joint.name(), default_effort_limit_Nm)
            if effort is None:
                raise ArmModelError(
                    f"{path}: joint {joint.name()!r} has no actuator and no effort limit (give it "
                    f"<limit effort=...> or a <transmission>, or pass default_effort_limit_Nm)"
                )
            name, rotor, ratio, gains = f"{joint.name()}_actuator", 0.0, 1.0, None
            added.append(joint.name())
        actuator = plant.AddJointActuator(name, joint, effort)
        actuator.set_default_rotor_inertia(rotor)
        actuator.set_default_gear_ratio(ratio)
        if gains is not None:
            actuator.set_controller_gains(gains)
    return tuple(added)


def revolute_chain(plant: MultibodyPlant, path: Path, tool: Frame) -> tuple[RevoluteJoint, ...]:
    """Revolute joints from the world to the tool body, base first: all of the arm's model instance's
    degrees of freedom, the plant's first positions (a contact world's movable bodies follow them)."""
    chain = []
    for joint in path_to_world(plant, path, tool):
        if joint.num_velocities() == 1:
            if not isinstance(joint, RevoluteJoint):
                raise ArmModelError(
                    f"{path}: joint {joint.name()!r} is {joint.type_name()}; only revolute joints are supported"
                )
            chain.append(joint)
        elif joint.num_velocities() != 0:
            raise ArmModelError(
                f"{path}: joint {joint.name()!r} is {joint.type_name()}; only revolute and fixed joints are supported"
            )
    chain.reverse()
    dofs = plant.num_positions(tool.model_instance())  # the arm's own (a contact world's come after them)
    if len(chain) != dofs:
        raise ArmModelError(
            f"{path}: the model has {dofs} degrees of freedom but the base-to-tool "
            f"chain has {len(chain)}: only serial arms are supported"
        )
    if [j.position_start() for j in chain] != list(range(len(chain))):
        raise ArmModelError(f"{path}: the plant's position order is not the chain order")
    return tuple(chain)


def check_inertias(plant: MultibodyPlant, path: Path, chain) -> None:
    """Each link moved by a joint (its bodies up to the next joint) must have mass."""
    outboard = [outboard_bodies(plant, j.child_body().index()) for j in chain]
    for k, joint in enumerate(chain):
        link = outboard[k] - (outboard[k + 1] if k + 1 < len(chain) else set())
        if sum(plant.get_body(b).default_mass() for b in link) <= 0.0:
            names = ", ".join(sorted(plant.get_body(b).name() for b in link))
            raise ArmModelError(f"{path}: the link moved by {joint.name()!r} ({names}) has no mass/inertia")


def check_actuators(plant: MultibodyPlant, path: Path, chain) -> None:
    """The actuators must be one per chain joint, in chain order; raises ArmModelError otherwise."""
    joints = [plant.get_joint_actuator(a).joint().index() for a in plant.GetJointActuatorIndices()]
    if joints != [j.index() for j in chain]:
        raise ArmModelError(f"{path}: the actuators are not one per chain joint in chain order")
