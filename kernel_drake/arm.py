"""The arm: load a serial revolute arm into a MultibodyPlant and name its parts.

`load_arm` gives a finalized, stand-alone plant for kinematics (the sensibility library);
`add_arm` adds the same model to a `DiagramBuilder` with a SceneGraph for simulation.
Both weld the base to the world and return an `Arm`: the plant, the revolute chain from
base to tool in the plant's position order, the tool frame and the force/torque sensor weld.
Everything the default model needs ships in `models/` (no remote `package://` downloads).

**Third-party models** (URDF or SDFormat; both functions treat them alike): the file is read by
`kernel_drake.model_file` (collisions dropped, `package://` resolved), then

* *side joints* (gripper fingers, anything movable off the base-to-tool path) are welded at
  their default position, clamped into their limits, so `Arm.joints` is the base-to-tool
  revolute chain and the plant's positions are exactly those. Their actuators and the model's
  coupler constraints (URDF `<mimic>`, which would only couple side joints once they are
  welded; a continuous plant supports none) are removed. `Arm.welded_joints` names them.
* *Actuators*: a chain joint without one (a URDF without `<transmission>`) gets a
  `JointActuator` whose effort limit is the joint's effort limit in the file; with none,
  `default_effort_limit_Nm` is used, and if that is None too, loading fails naming the joint.
  Actuators are kept in chain order (the servo's torque vector is in joint order).
  `Arm.added_actuators` names the new ones.
* *Missing inertias* stay an error: every link moved by a chain joint must have mass.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.math import RigidTransform
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlant, MultibodyPlantConfig
from pydrake.multibody.tree import Frame, Joint, ModelInstanceIndex, PrismaticJoint, RevoluteJoint

from kernel_drake.model_file import ArmModelError, ModelFile, parse, prepare

MODELS_DIR = Path(__file__).resolve().parent.parent / "models"
DEFAULT_MODEL = MODELS_DIR / "vs6354b_7dof.urdf"
SENSOR_JOINT = "ft_sensor"

# Start configuration of the paper's experiments on the default arm (rad). The paper gives none;
# `scripts/choose_start.py` reproduces the choice (tool in front at working height, the kernel
# pairing the paper reports, the best-conditioned such posture). See models/README.md.
PAPER_START_Q_RAD = (0.0, 0.35, 0.7, 0.4, -1.2, 0.65, 0.3)


@dataclass(frozen=True)
class Arm:
    """A serial revolute arm in a finalized MultibodyPlant.

    `joints` are the revolute joints from base to tool; `q` index i belongs to `joints[i]`
    (the plant's position order is checked to be the chain order). Angles in rad.
    """

    plant: MultibodyPlant
    model_instance: ModelInstanceIndex
    model_path: Path
    joints: tuple[RevoluteJoint, ...]
    base_frame: Frame
    tool_frame: Frame
    sensor_joint: Joint | None
    scene_graph: object | None = None
    context: object | None = None  # a plant context of its own, for kinematics queries
    welded_joints: tuple[str, ...] = ()  # side joints welded at their default position
    added_actuators: tuple[str, ...] = ()  # chain joints that had no actuator in the model
    world_frame: Frame | None = None  # plant.world_frame(), kept for the kinematics hot paths

    def tool_pose(self, q) -> RigidTransform:
        """X_WT: the tool frame's pose in the world at configuration q (rad)."""
        self.plant.SetPositions(self.context, q)
        return self.tool_frame.CalcPoseInWorld(self.context)

    @property
    def n(self) -> int:
        """Number of joints (= positions = velocities)."""
        return len(self.joints)

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(j.name() for j in self.joints)

    @property
    def last_body(self):
        """The body the tool frame is fixed to (where pushes are applied)."""
        return self.tool_frame.body()

    @property
    def sensor_frame(self) -> Frame | None:
        """The sensor frame S: the child frame of the `ft_sensor` weld (on the tool side)."""
        return None if self.sensor_joint is None else self.sensor_joint.frame_on_child()

    @property
    def q_lower_rad(self) -> np.ndarray:
        return self.plant.GetPositionLowerLimits()

    @property
    def q_upper_rad(self) -> np.ndarray:
        return self.plant.GetPositionUpperLimits()

    @property
    def v_limit_rad_per_s(self) -> np.ndarray:
        return self.plant.GetVelocityUpperLimits()

    @property
    def effort_limit_Nm(self) -> np.ndarray:
        """Effort limit of each joint's actuator, in joint order (inf where none)."""
        limits = np.full(self.n, np.inf)
        for index in self.plant.GetJointActuatorIndices():
            actuator = self.plant.get_joint_actuator(index)
            limits[actuator.joint().velocity_start()] = actuator.effort_limit()
        return limits

    def joint_index(self, name: str) -> int:
        """Position index of the joint called `name`."""
        try:
            return self.joint_names.index(name)
        except ValueError:
            raise ArmModelError(
                f"{self.model_path}: no joint {name!r} in the chain; joints are "
                f"{', '.join(self.joint_names)}"
            ) from None

    def bodies_outboard_of_sensor(self) -> list:
        """Bodies whose weight and push the sensor carries (the subtree beyond the weld)."""
        if self.sensor_joint is None:
            return []
        indices = _outboard_bodies(self.plant, self.sensor_joint.child_body().index())
        return [self.plant.get_body(i) for i in sorted(indices)]


def _outboard_bodies(plant: MultibodyPlant, body_index) -> set:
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


def _resolve_model(model_path) -> Path:
    path = DEFAULT_MODEL if model_path is None else Path(model_path)
    if not path.is_file():
        raise ArmModelError(f"{path}: model file not found")
    if path.suffix.lower() not in (".urdf", ".sdf", ".xml"):
        raise ArmModelError(f"{path}: expected a URDF (.urdf) or SDFormat (.sdf) file")
    return path


# -- building the arm (before Finalize) ----------------------------------------------------------

def _weld_base(plant: MultibodyPlant, instance, path: Path, base_frame: str | None) -> Frame:
    if base_frame is not None:
        if not plant.HasFrameNamed(base_frame, instance):
            raise ArmModelError(f"{path}: no frame {base_frame!r} to weld as the base")
        frame = plant.GetFrameByName(base_frame, instance)
    else:
        # The root of the model: the body that is no joint's child.
        children = {plant.get_joint(j).child_body().index() for j in plant.GetJointIndices(instance)}
        roots = [b for b in plant.GetBodyIndices(instance) if b not in children]
        if len(roots) != 1:
            raise ArmModelError(f"{path}: cannot tell the base body; name it with base_frame")
        frame = plant.get_body(roots[0]).body_frame()
    if frame.body().index() != plant.world_body().index():
        already_welded = any(
            plant.get_joint(j).child_body().index() == frame.body().index()
            for j in plant.GetJointIndices()
        )
        if not already_welded:
            plant.WeldFrames(plant.world_frame(), frame)
    return frame


def _tool(plant: MultibodyPlant, instance, path: Path, tool_frame: str) -> Frame:
    if not plant.HasFrameNamed(tool_frame, instance):
        raise ArmModelError(f"{path}: no frame {tool_frame!r} for the tool")
    return plant.GetFrameByName(tool_frame, instance)


def _path_to_world(plant: MultibodyPlant, path: Path, tool: Frame) -> list:
    """The joints from the tool body to the world (tool first): the base-to-tool path."""
    joint_by_child = {}
    for j in plant.GetJointIndices():
        joint = plant.get_joint(j)
        joint_by_child[joint.child_body().index()] = joint
    joints, body = [], tool.body().index()
    while body != plant.world_body().index():
        joint = joint_by_child.get(body)
        if joint is None:
            raise ArmModelError(f"{path}: the tool body is not connected to the world")
        joints.append(joint)
        body = joint.parent_body().index()
    return joints


def _default_pose(joint) -> RigidTransform | None:
    """X_FM of a one-degree-of-freedom joint at its default position, clamped into its limits."""
    q = float(np.clip(joint.default_positions()[0], joint.position_lower_limits()[0],
                      joint.position_upper_limits()[0]))
    if isinstance(joint, RevoluteJoint):
        return RigidTransform(AngleAxis(q, joint.revolute_axis()), np.zeros(3))
    if isinstance(joint, PrismaticJoint):
        return RigidTransform(q * joint.translation_axis())
    return None


def _weld_side_joints(plant: MultibodyPlant, instance, path: Path, on_path: set) -> tuple[str, ...]:
    """Weld every movable joint of the model that is not on the base-to-tool path."""
    side = [plant.get_joint(j) for j in plant.GetJointIndices(instance)
            if plant.get_joint(j).num_velocities() > 0 and j not in on_path]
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


def _ensure_actuators(plant: MultibodyPlant, instance, path: Path, chain, model: ModelFile,
                      default_effort_limit_Nm: float | None) -> tuple[str, ...]:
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
            kept[joint.index()] = (actuator.name(), actuator.effort_limit(), actuator.default_rotor_inertia(),
                                   actuator.default_gear_ratio(), gains)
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


# -- checks (after Finalize) ---------------------------------------------------------------------

def _chain(plant: MultibodyPlant, path: Path, tool: Frame) -> tuple[RevoluteJoint, ...]:
    """Revolute joints from the world to the tool body, base first."""
    chain = []
    for joint in _path_to_world(plant, path, tool):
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
    if len(chain) != plant.num_positions():
        raise ArmModelError(
            f"{path}: the model has {plant.num_positions()} degrees of freedom but the base-to-tool "
            f"chain has {len(chain)}: only serial arms are supported"
        )
    if [j.position_start() for j in chain] != list(range(len(chain))):
        raise ArmModelError(f"{path}: the plant's position order is not the chain order")
    return tuple(chain)


def _check_inertias(plant: MultibodyPlant, path: Path, chain) -> None:
    """Each link moved by a joint (its bodies up to the next joint) must have mass."""
    outboard = [_outboard_bodies(plant, j.child_body().index()) for j in chain]
    for k, joint in enumerate(chain):
        link = outboard[k] - (outboard[k + 1] if k + 1 < len(chain) else set())
        if sum(plant.get_body(b).default_mass() for b in link) <= 0.0:
            names = ", ".join(sorted(plant.get_body(b).name() for b in link))
            raise ArmModelError(f"{path}: the link moved by {joint.name()!r} ({names}) has no mass/inertia")


def _check_actuators(plant: MultibodyPlant, path: Path, chain) -> None:
    joints = [plant.get_joint_actuator(a).joint().index() for a in plant.GetJointActuatorIndices()]
    if joints != [j.index() for j in chain]:
        raise ArmModelError(f"{path}: the actuators are not one per chain joint in chain order")


def _finish(plant, instance, path: Path, base: Frame, tool: Frame, scene_graph=None, *,
            welded=(), added=()) -> Arm:
    chain = _chain(plant, path, tool)
    _check_inertias(plant, path, chain)
    _check_actuators(plant, path, chain)
    sensor = plant.GetJointByName(SENSOR_JOINT, instance) if plant.HasJointNamed(SENSOR_JOINT, instance) else None
    if sensor is not None and sensor.num_velocities() != 0:
        raise ArmModelError(f"{path}: joint {SENSOR_JOINT!r} must be a weld (fixed) joint")
    return Arm(plant, instance, path, chain, base, tool, sensor, scene_graph, plant.CreateDefaultContext(),
               welded_joints=tuple(welded), added_actuators=tuple(added), world_frame=plant.world_frame())


def _build(plant: MultibodyPlant, path: Path, *, tool_frame: str, base_frame: str | None, package_paths,
           default_effort_limit_Nm: float | None, scene_graph=None) -> Arm:
    """Parse, weld the base and the side joints, complete the actuators, finalize, check."""
    model = prepare(path)
    instance = parse(plant, path, model, package_paths)
    base = _weld_base(plant, instance, path, base_frame)
    tool = _tool(plant, instance, path, tool_frame)
    on_path = _path_to_world(plant, path, tool)
    welded = _weld_side_joints(plant, instance, path, {j.index() for j in on_path})
    chain = [j for j in reversed(_path_to_world(plant, path, tool)) if j.num_velocities() > 0]
    for joint in chain:
        if not isinstance(joint, RevoluteJoint):
            raise ArmModelError(
                f"{path}: joint {joint.name()!r} is {joint.type_name()}; only revolute joints are supported"
            )
    added = _ensure_actuators(plant, instance, path, chain, model, default_effort_limit_Nm)
    plant.Finalize()
    return _finish(plant, instance, path, base, tool, scene_graph, welded=welded, added=added)


class _ContinuousJointLimitFilter(logging.Filter):
    """Drops Drake's warning that a continuous plant ignores joint limits: the kernel source
    keeps the desired trajectory inside them instead (see kernel_drake.kernel_source)."""

    def filter(self, record: logging.LogRecord) -> bool:
        return "does not handle joint limits for continuous models" not in record.getMessage()


logging.getLogger("drake").addFilter(_ContinuousJointLimitFilter())


def load_arm(model_path=None, *, tool_frame: str = "tool", base_frame: str | None = None,
             package_paths: Mapping | None = None, default_effort_limit_Nm: float | None = None) -> Arm:
    """Load a serial revolute arm (default: the paper's 7-DOF arm) into a finalized plant.

    `model_path`: URDF or SDFormat file (None: `models/vs6354b_7dof.urdf`); `tool_frame`:
    the frame whose pose the kernel keeps; `base_frame`: the frame welded to the world
    (None: the model's root body); `package_paths`: {package name: folder} for `package://`
    URIs the model's own folders do not provide; `default_effort_limit_Nm`: the effort limit of
    an actuator added to a joint whose model gives none. Third-party models: see the module
    docstring. Raises ArmModelError naming the file and the reason.
    """
    path = _resolve_model(model_path)
    return _build(MultibodyPlant(time_step=0.0), path, tool_frame=tool_frame, base_frame=base_frame,
                  package_paths=package_paths, default_effort_limit_Nm=default_effort_limit_Nm)


def add_arm(*, builder, model_path=None, tool_frame: str = "tool", base_frame: str | None = None,
            time_step_s: float = 0.0, package_paths: Mapping | None = None,
            default_effort_limit_Nm: float | None = None) -> Arm:
    """Add the arm, with a SceneGraph, to `builder`; the plant is named "arm.plant".

    Same arguments as `load_arm`; `time_step_s` = 0 gives a continuous plant.
    """
    path = _resolve_model(model_path)
    plant, scene_graph = AddMultibodyPlant(MultibodyPlantConfig(time_step=time_step_s), builder)
    plant.set_name("arm.plant")
    scene_graph.set_name("scene_graph")
    return _build(plant, path, tool_frame=tool_frame, base_frame=base_frame, package_paths=package_paths,
                  default_effort_limit_Nm=default_effort_limit_Nm, scene_graph=scene_graph)
