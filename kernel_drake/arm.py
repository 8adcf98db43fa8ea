"""The arm: load a serial revolute arm into a MultibodyPlant and name its parts.

`load_arm` gives a finalized, stand-alone plant for kinematics (the sensibility library);
`add_arm` adds the same model to a `DiagramBuilder` with a SceneGraph for simulation.
Both weld the base to the world and return an `Arm`: the plant, the revolute chain from
base to tool in the plant's position order, the tool frame and the force/torque sensor weld.
Everything the default model needs ships in `models/` (no remote `package://` downloads).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlant, MultibodyPlantConfig
from pydrake.multibody.tree import Frame, Joint, ModelInstanceIndex, RevoluteJoint

MODELS_DIR = Path(__file__).resolve().parent.parent / "models"
DEFAULT_MODEL = MODELS_DIR / "vs6354b_7dof.urdf"
SENSOR_JOINT = "ft_sensor"

# Start configuration of the paper's experiments on the default arm (rad). The paper gives none;
# `scripts/choose_start.py` reproduces the choice (tool in front at working height, the kernel
# pairing the paper reports, the best-conditioned such posture). See models/README.md.
PAPER_START_Q_RAD = (0.0, 0.35, 0.7, 0.4, -1.2, 0.65, 0.3)


class ArmModelError(ValueError):
    """The model file cannot be used as a serial revolute arm (message names file and reason)."""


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


def _parse(plant: MultibodyPlant, path: Path) -> ModelInstanceIndex:
    try:
        instances = Parser(plant).AddModels(str(path))
    except RuntimeError as error:
        first_line = str(error).strip().splitlines()[0] if str(error).strip() else "parse error"
        raise ArmModelError(f"{path}: {first_line}") from None
    if len(instances) != 1:
        raise ArmModelError(f"{path}: expected one model, found {len(instances)}")
    return instances[0]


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


def _chain(plant: MultibodyPlant, path: Path, tool: Frame) -> tuple[RevoluteJoint, ...]:
    """Revolute joints from the world to the tool body, base first."""
    joint_by_child = {}
    for j in plant.GetJointIndices():
        joint = plant.get_joint(j)
        joint_by_child[joint.child_body().index()] = joint
    chain = []
    body = tool.body().index()
    while body != plant.world_body().index():
        joint = joint_by_child.get(body)
        if joint is None:
            raise ArmModelError(f"{path}: the tool body is not connected to the world")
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
        body = joint.parent_body().index()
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


def _finish(plant, instance, path: Path, base: Frame, tool_frame: str, scene_graph=None) -> Arm:
    if not plant.HasFrameNamed(tool_frame, instance):
        raise ArmModelError(f"{path}: no frame {tool_frame!r} for the tool")
    tool = plant.GetFrameByName(tool_frame, instance)
    chain = _chain(plant, path, tool)
    _check_inertias(plant, path, chain)
    sensor = plant.GetJointByName(SENSOR_JOINT, instance) if plant.HasJointNamed(SENSOR_JOINT, instance) else None
    if sensor is not None and sensor.num_velocities() != 0:
        raise ArmModelError(f"{path}: joint {SENSOR_JOINT!r} must be a weld (fixed) joint")
    return Arm(plant, instance, path, chain, base, tool, sensor, scene_graph, plant.CreateDefaultContext())


class _ContinuousJointLimitFilter(logging.Filter):
    """Drops Drake's warning that a continuous plant ignores joint limits: the kernel source
    keeps the desired trajectory inside them instead (see kernel_drake.kernel_source)."""

    def filter(self, record: logging.LogRecord) -> bool:
        return "does not handle joint limits for continuous models" not in record.getMessage()


logging.getLogger("drake").addFilter(_ContinuousJointLimitFilter())


def load_arm(model_path=None, *, tool_frame: str = "tool", base_frame: str | None = None) -> Arm:
    """Load a serial revolute arm (default: the paper's 7-DOF arm) into a finalized plant.

    `model_path`: URDF or SDFormat file (None: `models/vs6354b_7dof.urdf`); `tool_frame`:
    the frame whose pose the kernel keeps; `base_frame`: the frame welded to the world
    (None: the model's root body). Raises ArmModelError naming the file and the reason.
    """
    path = _resolve_model(model_path)
    plant = MultibodyPlant(time_step=0.0)
    instance = _parse(plant, path)
    base = _weld_base(plant, instance, path, base_frame)
    plant.Finalize()
    return _finish(plant, instance, path, base, tool_frame)


def add_arm(*, builder, model_path=None, tool_frame: str = "tool", base_frame: str | None = None,
            time_step_s: float = 0.0) -> Arm:
    """Add the arm, with a SceneGraph, to `builder`; the plant is named "arm.plant".

    Same arguments as `load_arm`; `time_step_s` = 0 gives a continuous plant.
    """
    path = _resolve_model(model_path)
    plant, scene_graph = AddMultibodyPlant(MultibodyPlantConfig(time_step=time_step_s), builder)
    plant.set_name("arm.plant")
    scene_graph.set_name("scene_graph")
    instance = _parse(plant, path)
    base = _weld_base(plant, instance, path, base_frame)
    plant.Finalize()
    return _finish(plant, instance, path, base, tool_frame, scene_graph)
