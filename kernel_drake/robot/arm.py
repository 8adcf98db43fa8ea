"""The arm: load a serial revolute arm into a MultibodyPlant and name its parts.

`load_arm` gives a finalized, stand-alone plant for kinematics (the sensibility library);
`add_arm` adds the same model to a `DiagramBuilder` with a SceneGraph for simulation.
Both weld the base to the world and return an `Arm`: the plant, the revolute chain from
base to tool in the plant's position order, the tool frame and the force/torque sensor weld.
Everything the default model needs ships in `models/` (no remote `package://` downloads).

**Third-party models** (URDF or SDFormat; both functions treat them alike): the file is read by
`kernel_drake.robot.model_file` (bounded, read once, checked by `kernel_drake.robot.model_checks`; collisions
dropped, `package://` resolved; Drake's log held back until the arm is built), then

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
* *A force/torque sensor* (`sensor_between=[PARENT, CHILD]`, the scenario's `arm.sensor_between`):
  an `ft_sensor` weld and sensor body inserted between two links (`kernel_drake.robot.sensor_weld`).
* *Package paths*: `model_path` may be `package://NAME/PATH` (`kernel_drake.robot.model_packages`).
"""

import contextlib
import logging
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlant, MultibodyPlantConfig
from pydrake.multibody.tree import Frame, Joint, ModelInstanceIndex, RevoluteJoint

from kernel_drake.data import MODELS_DIR  # the shipped models (package data)
from kernel_drake.robot.arm_config import PAPER_START_Q_RAD as PAPER_START_Q_RAD
from kernel_drake.robot.arm_config import ArmConfig as ArmConfig  # the `arm` section, named here too
from kernel_drake.robot.chain import (
    check_actuators,
    check_inertias,
    ensure_actuators,
    outboard_bodies,
    path_to_world,
    revolute_chain,
    weld_side_joints,
)
from kernel_drake.robot.model_file import ArmModelError, ModelFile, drake_log_held, named_source, parse, prepare
from kernel_drake.robot.model_packages import resolve_model
from kernel_drake.robot.sensor_weld import SENSOR_JOINT, insert_sensor_weld

DEFAULT_MODEL = MODELS_DIR / "vs6354b_7dof.urdf"


@dataclass(frozen=True)
class Arm:
    """A serial revolute arm in a finalized MultibodyPlant.

    `joints` are the revolute joints from base to tool; `q` index i belongs to `joints[i]`
    (the plant's position order is checked to be the chain order). Angles in rad. A contact world's
    movable bodies (`kernel_drake.systems.contact.add_breakable_body`) add degrees of freedom after the
    arm's n: q, limits, Jacobian columns and the arm's state port (`state_output_port`) are the arm's.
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
    # SetPositions' leading arguments for the arm's q: () when the plant holds the arm alone (the plain
    # call), (model_instance,) when a contact world's movable bodies add degrees of freedom after it
    instance_args: tuple = ()

    def tool_pose(self, q) -> RigidTransform:
        """X_WT: the tool frame's pose in the world at configuration q (rad)."""
        self.plant.SetPositions(self.context, *self.instance_args, q)
        return self.tool_frame.CalcPoseInWorld(self.context)

    def gravity_torque_Nm(self, q) -> np.ndarray:
        """g(q) (N·m): the joint torques that hold the arm still against gravity at q (rad)."""
        self.plant.SetPositions(self.context, *self.instance_args, q)
        tau = -self.plant.CalcGravityGeneralizedForces(self.context)
        return tau[: self.n] if self.instance_args else tau

    @property
    def state_output_port(self):
        """The plant's output port of the arm's state [q; v] (2n), without a contact world's bodies."""
        return self.plant.get_state_output_port(self.model_instance)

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
        return self.plant.GetPositionLowerLimits()[: self.n]

    @property
    def q_upper_rad(self) -> np.ndarray:
        return self.plant.GetPositionUpperLimits()[: self.n]

    @property
    def v_limit_rad_per_s(self) -> np.ndarray:
        return self.plant.GetVelocityUpperLimits()[: self.n]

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
                f"{self.model_path}: no joint {name!r} in the chain; joints are {', '.join(self.joint_names)}"
            ) from None

    def bodies_outboard_of_sensor(self) -> list:
        """Bodies whose weight and push the sensor carries (the subtree beyond the weld)."""
        if self.sensor_joint is None:
            return []
        indices = outboard_bodies(self.plant, self.sensor_joint.child_body().index())
        return [self.plant.get_body(i) for i in sorted(indices)]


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
        if not roots:  # the file welds its base to the world itself (a URDF link named "world")
            joints = [plant.get_joint(j) for j in plant.GetJointIndices(instance)]
            roots = [j.child_body().index() for j in joints if j.parent_body().index() == plant.world_body().index()]
        if len(roots) != 1:
            raise ArmModelError(f"{path}: cannot tell the base body; name it with base_frame")
        frame = plant.get_body(roots[0]).body_frame()
    if frame.body().index() != plant.world_body().index():
        already_welded = any(
            plant.get_joint(j).child_body().index() == frame.body().index() for j in plant.GetJointIndices()
        )
        if not already_welded:
            plant.WeldFrames(plant.world_frame(), frame)
    return frame


def _tool(plant: MultibodyPlant, instance, path: Path, tool_frame: str) -> Frame:
    if not plant.HasFrameNamed(tool_frame, instance):
        raise ArmModelError(f"{path}: no frame {tool_frame!r} for the tool")
    return plant.GetFrameByName(tool_frame, instance)


def _finish(plant, instance, path: Path, base: Frame, tool: Frame, scene_graph=None, *, welded=(), added=()) -> Arm:
    chain = revolute_chain(plant, path, tool)
    check_inertias(plant, path, chain)
    check_actuators(plant, path, chain)
    sensor = plant.GetJointByName(SENSOR_JOINT, instance) if plant.HasJointNamed(SENSOR_JOINT, instance) else None
    if sensor is not None and sensor.num_velocities() != 0:
        raise ArmModelError(f"{path}: joint {SENSOR_JOINT!r} must be a weld (fixed) joint")
    return Arm(
        plant,
        instance,
        path,
        chain,
        base,
        tool,
        sensor,
        scene_graph,
        plant.CreateDefaultContext(),
        welded_joints=tuple(welded),
        added_actuators=tuple(added),
        world_frame=plant.world_frame(),
        instance_args=() if plant.num_positions() == len(chain) else (instance,),
    )


def _build(plant: MultibodyPlant, path: Path, **kwargs) -> Arm:
    """Read and check the model file, then `_assemble`, with Drake's log held back until it
    succeeds (dropped if it fails: the one line of the error says what is wrong) and Drake's own
    refusals of the model (a loop of joints at Finalize, ...) as one-line ArmModelErrors."""
    with drake_log_held() as log:
        model = prepare(path)
        log.rename = lambda text: named_source(text, path, model)
        log.model = (path.name, model.file_type.upper())
        try:
            arm = _assemble(plant, path, model, **kwargs)
        except RuntimeError as error:
            first = (str(error).strip().splitlines() or ["Drake refused the model"])[0]
            raise ArmModelError(f"{path}: {named_source(first, path, model)}") from None
    for warning in model.warnings:
        logging.getLogger("kernel_drake").warning(f"{path}: {warning}")
    return arm


def _assemble(
    plant: MultibodyPlant,
    path: Path,
    model: ModelFile,
    *,
    tool_frame: str,
    base_frame: str | None,
    package_paths,
    default_effort_limit_Nm: float | None,
    sensor_between=(),
    scene_graph=None,
    scene=None,
) -> Arm:
    """Parse, weld the base and the side joints, insert a sensor weld, complete the actuators, add the
    `scene` (a callable `(plant, tool_frame)`, e.g. a contact world), finalize, check."""
    instance = parse(plant, path, model, package_paths)
    base = _weld_base(plant, instance, path, base_frame)
    tool = _tool(plant, instance, path, tool_frame)
    on_path = path_to_world(plant, path, tool)
    welded = weld_side_joints(plant, instance, path, {j.index() for j in on_path})
    insert_sensor_weld(plant, instance, path, sensor_between)
    chain = [j for j in reversed(path_to_world(plant, path, tool)) if j.num_velocities() > 0]
    for joint in chain:
        if not isinstance(joint, RevoluteJoint):
            raise ArmModelError(
                f"{path}: joint {joint.name()!r} is {joint.type_name()}; only revolute joints are supported"
            )
    added = ensure_actuators(plant, instance, path, chain, model, default_effort_limit_Nm)
    if scene is not None:
        scene(plant, tool)
    _finalize(plant)
    return _finish(plant, instance, path, base, tool, scene_graph, welded=welded, added=added)


class _ContinuousJointLimitFilter(logging.Filter):
    """Drops Drake's warning that a continuous plant ignores joint limits: the kernel source
    keeps the desired trajectory inside them instead (see kernel_drake.systems.kernel_source)."""

    def filter(self, record: logging.LogRecord) -> bool:
        return "does not handle joint limits for continuous models" not in record.getMessage()


@contextlib.contextmanager
def quiet_continuous_joint_limits():
    """Within the block, Drake's warning that a continuous plant ignores joint limits is dropped
    (Drake logs it at Finalize and at the first step of a simulation); nothing else is."""
    drake_log, quiet = logging.getLogger("drake"), _ContinuousJointLimitFilter()
    drake_log.addFilter(quiet)
    try:
        yield
    finally:
        drake_log.removeFilter(quiet)


def _finalize(plant: MultibodyPlant) -> None:
    with quiet_continuous_joint_limits():
        plant.Finalize()


def load_arm(
    model_path=None,
    *,
    tool_frame: str = "tool",
    base_frame: str | None = None,
    package_paths: Mapping | None = None,
    default_effort_limit_Nm: float | None = None,
    sensor_between=(),
) -> Arm:
    """Load a serial revolute arm (default: the paper's 7-DOF arm) into a finalized plant.

    `model_path`: URDF or SDFormat file, or `package://NAME/PATH` (None: `models/vs6354b_7dof.urdf`);
    `tool_frame`: the frame whose pose the kernel keeps; `base_frame`: the frame welded to the world
    (None: the model's root body); `package_paths`: {package name: folder} for `package://`
    URIs the model's own folders do not provide; `default_effort_limit_Nm`: the effort limit of
    an actuator added to a joint whose model gives none; `sensor_between`: [PARENT, CHILD] links
    to insert an `ft_sensor` weld between (`kernel_drake.robot.sensor_weld`; () = none). Third-party
    models: see the module docstring. Raises ArmModelError naming the file and the reason.
    """
    options = dict(tool_frame=tool_frame, base_frame=base_frame, default_effort_limit_Nm=default_effort_limit_Nm,
                   sensor_between=sensor_between)  # fmt: skip
    return _load(MultibodyPlant(time_step=0.0), model_path, package_paths, options)


def _load(plant: MultibodyPlant, model_path, package_paths, options: dict, scene_graph=None) -> Arm:
    """Resolve the model's path (`package://` included) and build the arm in `plant`."""
    path, package_paths = resolve_model(model_path, package_paths, DEFAULT_MODEL)
    return _build(plant, path, package_paths=package_paths, scene_graph=scene_graph, **options)


def add_arm(
    *,
    builder,
    model_path=None,
    tool_frame: str = "tool",
    base_frame: str | None = None,
    time_step_s: float = 0.0,
    package_paths: Mapping | None = None,
    default_effort_limit_Nm: float | None = None,
    sensor_between=(),
    plant_config: MultibodyPlantConfig | None = None,
    scene=None,
) -> Arm:
    """Add the arm, with a SceneGraph, to `builder`; the plant is named "arm.plant".

    Same arguments as `load_arm`; `time_step_s` = 0 gives a continuous plant. `plant_config`, if
    given, is Drake's whole plant configuration instead (time step, contact approximation, ...).
    `scene`, if given, is called as `scene(plant, tool_frame)` just before the plant is finalized:
    what it registers (the bodies and geometry of `kernel_drake.systems.contact`) joins the arm's
    plant and SceneGraph.
    """
    config = MultibodyPlantConfig(time_step=time_step_s) if plant_config is None else plant_config
    plant, scene_graph = AddMultibodyPlant(config, builder)
    plant.set_name("arm.plant")
    scene_graph.set_name("scene_graph")
    options = dict(tool_frame=tool_frame, base_frame=base_frame, default_effort_limit_Nm=default_effort_limit_Nm,
                   sensor_between=sensor_between, scene=scene)  # fmt: skip
    return _load(plant, model_path, package_paths, options, scene_graph)
