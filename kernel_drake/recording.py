"""3-D recordings: a run replayed in Drake's Meshcat and exported as one standalone HTML file.

The replay uses the run's logs (no second simulation): for every frame the logged joint angles
pose the arm's MultibodyPlant, Drake's `MeshcatVisualizer` publishes it into a recording
(`Meshcat.StartRecording` / `PublishRecording` / `StaticHtml`), and the extras are moved or
shown in the same recording. A recording holds only transforms and properties, so every extra
object is created before recording starts:

* the push, as a red arrow pointing at its point of application, its length 0.02 m/N;
* the path of the tool point: the theoretical one (from q_d) as a blue line, the measured one
  as orange dots that appear as the tool passes;
* the reference pose (the tool frame at the start) as an RGB triad.

Meshcat here is Drake's built-in one (`pydrake.geometry.Meshcat`); its `StaticHtml` inlines the
viewer's JavaScript, so the file plays offline.
"""

from pathlib import Path

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import (
    Cylinder,
    Meshcat,
    MeshcatCone,
    MeshcatVisualizer,
    MeshcatVisualizerParams,
    Rgba,
    Role,
    Sphere,
)
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import DiagramBuilder, LeafSystem

from kernel_drake.arm import add_arm
from kernel_drake.outputs import write_file

FRAMES_PER_SECOND = 30.0
ARROW_M_PER_N = 0.02
TRACE_POINTS = 60
PUSH_RGBA = Rgba(0.85, 0.1, 0.1, 1.0)


def _unit_z_to(u) -> RotationMatrix:
    return RotationMatrix.MakeFromOneVector(np.asarray(u, float), 2)


def _create_arrow(meshcat: Meshcat, path: str) -> None:
    """A unit-length shaft along +z ending at the origin, and a head at the origin."""
    meshcat.SetObject(f"{path}/shaft", Cylinder(0.006, 1.0), PUSH_RGBA)
    meshcat.SetObject(f"{path}/head", MeshcatCone(0.03, 0.015, 0.015), PUSH_RGBA)
    meshcat.SetProperty(path, "visible", False)


def _set_arrow(meshcat: Meshcat, path: str, p_W, f_W, time=None) -> None:
    """Point the arrow at p_W along the force f_W (N); hide it when the force is ~0."""
    magnitude = float(np.linalg.norm(f_W))
    kwargs = {} if time is None else {"time_in_recording": time}
    meshcat.SetProperty(path, "visible", magnitude > 1e-3, **kwargs)
    if magnitude <= 1e-3:
        return
    u = np.asarray(f_W) / magnitude
    length = ARROW_M_PER_N * magnitude
    R = _unit_z_to(u)
    # The cone's apex is at its origin and it opens along +z: turn it to open backwards.
    meshcat.SetTransform(path, RigidTransform(R, p_W), **kwargs)
    meshcat.SetTransform(f"{path}/head", RigidTransform(RotationMatrix.MakeXRotation(np.pi), [0, 0, 0]), **kwargs)
    meshcat.SetTransform(f"{path}/shaft", RigidTransform([0.0, 0.0, -0.03 - length / 2]), **kwargs)
    meshcat.SetProperty(f"{path}/shaft", "scale", [1.0, 1.0, length], **kwargs)


def _create_triad(meshcat: Meshcat, path: str, X_WF: RigidTransform, length=0.06, radius=0.003) -> None:
    for axis, rgba in enumerate((Rgba(1, 0, 0, 0.8), Rgba(0, 0.7, 0, 0.8), Rgba(0, 0, 1, 0.8))):
        R = {
            0: RotationMatrix.MakeYRotation(np.pi / 2),
            1: RotationMatrix.MakeXRotation(-np.pi / 2),
            2: RotationMatrix(),
        }[axis]
        offset = np.zeros(3)
        offset[axis] = length / 2
        meshcat.SetObject(f"{path}/{'xyz'[axis]}", Cylinder(radius, length), rgba)
        meshcat.SetTransform(f"{path}/{'xyz'[axis]}", RigidTransform(R, offset))
    meshcat.SetTransform(path, X_WF)


class PushArrowVisualizer(LeafSystem):
    """Live view: draws the push arrow in Meshcat at the visualizer's rate (input `force_W`, N,
    and the plant's `body_poses`)."""

    def __init__(self, meshcat: Meshcat, arm, point_L, period_s: float = 1 / 32):
        super().__init__()
        self._meshcat = meshcat
        self._body = int(arm.last_body.index())
        self._point = np.asarray(point_L, float)
        self._force_port = self.DeclareVectorInputPort("force_W", 3)
        self._poses_port = self.DeclareAbstractInputPort(
            "body_poses", AbstractValue.Make([RigidTransform()] * arm.plant.num_bodies())
        )
        _create_arrow(meshcat, "push")
        self.DeclarePeriodicPublishEvent(period_sec=period_s, offset_sec=0.0, publish=self._draw)

    def _draw(self, context):
        p_W = self._poses_port.Eval(context)[self._body].multiply(self._point)
        _set_arrow(self._meshcat, "push", p_W, self._force_port.Eval(context))


def add_visualization(*, builder, arm, meshcat: Meshcat, push_W, X_ref, scenario) -> dict:
    """Live visualization of a diagram being built: the arm, the push arrow (from the output port
    `push_W`, the total push force in W), the reference triad."""
    visualizer = MeshcatVisualizer.AddToBuilder(
        builder, arm.scene_graph, meshcat, MeshcatVisualizerParams(role=Role.kIllustration)
    )
    point = scenario.pushes[0].point_m if scenario.pushes else [0.0, 0.0, 0.0]
    arrow = builder.AddNamedSystem("push_arrow", PushArrowVisualizer(meshcat, arm, point))
    builder.Connect(push_W, arrow.GetInputPort("force_W"))
    builder.Connect(arm.plant.get_body_poses_output_port(), arrow.GetInputPort("body_poses"))
    _create_triad(meshcat, "reference_pose", X_ref)
    return {"visualizer": visualizer, "push_arrow": arrow}


def _frame_camera(meshcat: Meshcat, p_W_tool) -> None:
    """Look at the space between the base and the tool from the front left, above."""
    target = 0.5 * np.asarray(p_W_tool) + np.array([0.0, 0.0, 0.1])
    meshcat.SetCameraPose(camera_in_world=target + np.array([0.55, -0.75, 0.35]), target_in_world=target)


def _interpolate(t_s, values, times):
    return np.stack([np.interp(times, t_s, values[:, j]) for j in range(values.shape[1])], axis=1)


def record_run(run, scenario, meshcat: Meshcat, *, fps: float = FRAMES_PER_SECOND) -> str:
    """Replay `run` (a `kernel_drake.results.Run` of `scenario`) into a Meshcat recording; returns
    the standalone HTML. The meshcat scene is cleared first."""
    meshcat.Delete()
    meshcat.DeleteRecording()
    builder = DiagramBuilder()
    arm = add_arm(builder=builder, **scenario.arm.model_arguments())
    MeshcatVisualizer.AddToBuilder(builder, arm.scene_graph, meshcat, MeshcatVisualizerParams(role=Role.kIllustration))
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant_context = arm.plant.GetMyMutableContextFromRoot(context)

    times = np.arange(0.0, run.t_s[-1] + 1e-9, 1.0 / fps)
    q = _interpolate(run.t_s, run.q_rad, times)
    force = _interpolate(run.t_s, run.push_W_N, times)
    tool = _interpolate(run.t_s, run.tool_position_m["measured"], times)
    point_L = np.asarray(scenario.pushes[0].point_m if scenario.pushes else [0.0, 0.0, 0.0])

    X_ref = arm.tool_pose(run.q_rad[0])
    _frame_camera(meshcat, X_ref.translation())
    _create_triad(meshcat, "reference_pose", X_ref)
    meshcat.SetLine("path/theoretical", run.tool_position_m["theoretical"].T, 2.0, Rgba(0.1, 0.3, 0.9, 1.0))
    trace_frames = np.unique(np.linspace(0, times.size - 1, min(TRACE_POINTS, times.size)).astype(int))
    for k in trace_frames:
        meshcat.SetObject(f"path/measured/{k}", Sphere(0.003), Rgba(1.0, 0.5, 0.0, 1.0))
        meshcat.SetTransform(f"path/measured/{k}", RigidTransform(tool[k]))
        meshcat.SetProperty(f"path/measured/{k}", "visible", False)
    _create_arrow(meshcat, "push")

    meshcat.StartRecording(frames_per_second=fps, set_visualizations_while_recording=False)
    for k in trace_frames:
        meshcat.SetProperty(f"path/measured/{k}", "visible", False, time_in_recording=0.0)
    last_body = arm.last_body.body_frame()
    for i, t in enumerate(times):
        arm.plant.SetPositions(plant_context, q[i])
        context.SetTime(t)
        diagram.ForcedPublish(context)
        p_W = last_body.CalcPoseInWorld(plant_context).multiply(point_L)
        _set_arrow(meshcat, "push", p_W, force[i], time=t)
        if i in trace_frames:
            meshcat.SetProperty(f"path/measured/{i}", "visible", True, time_in_recording=t)
    meshcat.StopRecording()
    meshcat.PublishRecording()
    return meshcat.StaticHtml()


def write_recording(path, run, scenario, meshcat: Meshcat | None = None) -> Path:
    """Record `run` and write the standalone HTML to `path` (atomically)."""
    meshcat = meshcat or Meshcat()
    html = record_run(run, scenario, meshcat)
    return write_file(path, lambda p: p.write_text(html))
