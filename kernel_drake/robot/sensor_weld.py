"""A 6-axis force/torque sensor weld inserted between two links of any model (`arm.sensor_between`).

The arm finds its sensor as the weld joint named `ft_sensor` (`kernel_drake.robot.arm.SENSOR_JOINT`);
the paper's arm has one in its file, a third-party arm gets one here. `insert_sensor_weld`, on the
parsed plant before `Finalize`, with `between = [PARENT, CHILD]` two links that a joint J connects
(PARENT J's parent, CHILD its child):

* adds a rigid body `ft_sensor_link`: a uniform solid disc of `SENSOR_MASS_KG` = 0.3 kg, radius
  `SENSOR_RADIUS_M` = 0.04 m and thickness `SENSOR_THICKNESS_M` = 0.02 m (a small commercial 6-axis
  sensor with its adapter plates), centred at J's origin with its axis along J's axis:
  I = m(3r² + h²)/12 = 1.3e-4 kg·m² about a diameter, m r²/2 = 2.4e-4 kg·m² about the axis;
* welds it to PARENT by a weld joint named `ft_sensor`, X_PS = X_PF, F being J's frame on PARENT:
  the sensor frame S (the weld's child frame: the sensor body's frame) is at J's origin, oriented
  as J's parent-side frame;
* re-creates J with the sensor body as its parent. Drake cannot re-parent a joint, so J is removed
  and an identical joint added: the same type (revolute, prismatic or fixed), name, axis, position,
  velocity and acceleration limits, damping and default position, the same frame on CHILD; its
  frame on the parent side is S (F's pose, now on the sensor body). J's actuator, which removing J
  removes, is re-added with its name, effort limit, rotor inertia, gear ratio and controller gains
  (`kernel_drake.robot.chain.ensure_actuators` then puts the actuators back in chain order).

The kinematics are the model's; the dynamics differ only by the sensor body's mass and inertia
(on PARENT's side of J). `kernel_drake.robot.arm` inserts the weld after welding the side joints (which
also removes the couplers: Drake removes no joint from a plant with constraints). Removing J leaves a
gap in the joint indices: the plant's reaction-forces port lists the joints in JointIndex order
without the removed ones, so its entry for the weld is at the weld's position in
`plant.GetJointIndices()`, not at its JointIndex. Each refusal is one line
`<file>: arm.sensor_between: <reason>`.
"""

from __future__ import annotations

import difflib
from pathlib import Path

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import PrismaticJoint, RevoluteJoint, SpatialInertia, WeldJoint

from kernel_drake.robot.model_file import ArmModelError

SENSOR_JOINT = "ft_sensor"
SENSOR_BODY = "ft_sensor_link"
SENSOR_MASS_KG = 0.3
SENSOR_RADIUS_M = 0.04
SENSOR_THICKNESS_M = 0.02
FIELD = "arm.sensor_between"


def sensor_inertia(axis) -> SpatialInertia:
    """The sensor body's spatial inertia about its origin (= its centre of mass), in its frame."""
    unit = np.asarray(axis, float) / np.linalg.norm(axis)
    return SpatialInertia.SolidCylinderWithMass(SENSOR_MASS_KG, SENSOR_RADIUS_M, SENSOR_THICKNESS_M, unit)


def _refuse(path: Path, reason: str) -> ArmModelError:
    return ArmModelError(f"{path}: {FIELD}: {reason}")


def _link(plant: MultibodyPlant, instance, path: Path, name: str):
    if plant.HasBodyNamed(name, instance):
        return plant.GetBodyByName(name, instance)
    links = [plant.get_body(b).name() for b in plant.GetBodyIndices(instance)]
    close = difflib.get_close_matches(name, links, n=1, cutoff=0.6)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    raise _refuse(path, f"no link {name!r} in the model{hint}")


def _joint_between(plant: MultibodyPlant, instance, path: Path, between) -> object:
    """The joint J whose parent is PARENT and child is CHILD, after every check of `between`."""
    if len(between) != 2:
        raise _refuse(path, f"expected 2 link names [PARENT, CHILD], got {len(between)}")
    if plant.HasJointNamed(SENSOR_JOINT, instance):
        raise _refuse(path, f"the model already has its own {SENSOR_JOINT!r} weld: leave {FIELD} empty")
    if plant.HasBodyNamed(SENSOR_BODY, instance):
        raise _refuse(path, f"the model already has a link called {SENSOR_BODY!r}, the name of the sensor body")
    parent, child = (_link(plant, instance, path, name) for name in between)
    if plant.num_constraints():  # Drake removes no joint then; the chain's couplers are not supported
        raise _refuse(path, "the model couples its chain joints (<mimic> or other constraints): not supported")
    if parent.index() == child.index():
        raise _refuse(path, f"PARENT and CHILD are the same link {parent.name()!r}")
    joints = [plant.get_joint(j) for j in plant.GetJointIndices()]
    joint = next((j for j in joints if j.child_body().index() == child.index()), None)
    if joint is None or joint.parent_body().index() == plant.world_body().index():
        raise _refuse(path, f"link {child.name()!r} is the model's base: no link of the model is its parent")
    if joint.parent_body().index() != parent.index():
        raise _refuse(
            path,
            f"link {child.name()!r} is not a child of {parent.name()!r}: its joint {joint.name()!r} "
            f"connects it to {joint.parent_body().name()!r}",
        )
    if not isinstance(joint, (RevoluteJoint, PrismaticJoint, WeldJoint)):
        raise _refuse(path, f"joint {joint.name()!r} is {joint.type_name()}; only revolute, prismatic and fixed joints")
    return joint


def _axis(joint) -> np.ndarray:
    if isinstance(joint, RevoluteJoint):
        return joint.revolute_axis()
    if isinstance(joint, PrismaticJoint):
        return joint.translation_axis()
    return np.array([0.0, 0.0, 1.0])


def _copy(joint, frame_on_parent, frame_on_child):
    """A joint like `joint` (not yet added), between these frames."""
    name = joint.name()
    if isinstance(joint, WeldJoint):
        return WeldJoint(name, frame_on_parent, frame_on_child, joint.X_FM())
    kind = RevoluteJoint if isinstance(joint, RevoluteJoint) else PrismaticJoint
    lower, upper = joint.position_lower_limits()[0], joint.position_upper_limits()[0]
    copy = kind(name, frame_on_parent, frame_on_child, _axis(joint), lower, upper, joint.default_damping())
    copy.set_velocity_limits(joint.velocity_lower_limits(), joint.velocity_upper_limits())
    copy.set_acceleration_limits(joint.acceleration_lower_limits(), joint.acceleration_upper_limits())
    copy.set_default_positions(joint.default_positions())
    return copy


def _remove_actuator(plant: MultibodyPlant, joint) -> tuple | None:
    """Remove `joint`'s actuator (if any); what re-adding it needs."""
    for index in plant.GetJointActuatorIndices():
        actuator = plant.get_joint_actuator(index)
        if actuator.joint().index() == joint.index():
            gains = actuator.get_controller_gains() if actuator.has_controller() else None
            kept = (actuator.name(), actuator.effort_limit(), actuator.default_rotor_inertia(),
                    actuator.default_gear_ratio(), gains)  # fmt: skip
            plant.RemoveJointActuator(actuator)
            return kept
    return None


def _readd_actuator(plant: MultibodyPlant, joint, kept) -> None:
    name, effort, rotor, ratio, gains = kept
    actuator = plant.AddJointActuator(name, joint, effort)
    actuator.set_default_rotor_inertia(rotor)
    actuator.set_default_gear_ratio(ratio)
    if gains is not None:
        actuator.set_controller_gains(gains)


def insert_sensor_weld(plant: MultibodyPlant, instance, path: Path, between) -> None:
    """Insert the `ft_sensor` weld and its body between links `between` = [PARENT, CHILD] (see the
    module docstring); nothing if `between` is empty. Before `Finalize`."""
    if not between:
        return
    joint = _joint_between(plant, instance, path, list(between))
    parent = joint.parent_body()
    X_PS = joint.frame_on_parent().GetFixedPoseInBodyFrame()
    frame_on_child = joint.frame_on_child().index()
    sensor = plant.AddRigidBody(SENSOR_BODY, instance, sensor_inertia(_axis(joint)))
    plant.AddJoint(WeldJoint(SENSOR_JOINT, parent.body_frame(), sensor.body_frame(), RigidTransform(X_PS)))
    replacement = _copy(joint, sensor.body_frame(), plant.get_frame(frame_on_child))
    actuator = _remove_actuator(plant, joint)
    plant.RemoveJoint(joint)
    replacement = plant.AddJoint(replacement)
    if actuator is not None:
        _readd_actuator(plant, replacement, actuator)
