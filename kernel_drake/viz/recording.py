"""3-D recordings: a run replayed in Drake's Meshcat and exported as one standalone HTML file.

The replay uses the run's logs (no second simulation): for every frame the logged joint angles
pose the arm's MultibodyPlant and its bodies are moved in a Meshcat recording
(`Meshcat.StartRecording` / `PublishRecording` / `StaticHtml`). A recording holds only
transforms and properties, so every object is created before recording starts
(`kernel_drake.viz.recording_scene` draws them):

* the arm ("arm/<body>"), and its start configuration as a translucent yellow ghost ("ghost");
* the tool paths magnified `path_scale` times (default ×100) about the reference tool point: the
  theoretical one (q_d through the model, "path/theoretical") as a dashed blue tube and the
  measured one ("path/measured") as a thinner green tube, with a marker of each moving along it;
* the push as a magenta arrow at its point of application, `arrow_m_per_N` long (0.02 m/N);
* the reference pose (the tool frame at the start) as an RGB triad;
* the joint readout ("joint_readout/q1" … "qn", beside the arm): one bar per joint, its height
  ∝ q − q0, on a panel whose edges are ± the readout's full scale;
* a floor grid under the base (Meshcat's own grid hidden: see `recording_scene.create_floor`).

A caption over the scene says the magnification, the colours and the scales. Long runs are
recorded at fewer frames per second (at most `MAX_ANIMATION_KEYS` keyframes), and mesh files over
`recording_scene.MESH_BUDGET_BYTES` are replaced by simplified copies, so that a recording stays
within a few MB. `quiet_meshcat()` builds a Meshcat without its "listening at" log line.

Meshcat here is Drake's built-in one (`pydrake.geometry.Meshcat`); its `StaticHtml` inlines the
viewer's JavaScript, so the file plays offline.
"""

from __future__ import annotations

import html as html_text
import logging
from pathlib import Path

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import Box, Meshcat, MeshcatVisualizer, MeshcatVisualizerParams, Rgba, Role, Sphere
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.meshcat import ContactVisualizer, ContactVisualizerParams
from pydrake.systems.framework import DiagramBuilder, LeafSystem

from kernel_drake.outputs import write_file
from kernel_drake.robot.arm import add_arm
from kernel_drake.viz import recording_scene as scene

FRAMES_PER_SECOND = 30.0
MAX_ANIMATION_KEYS = 12_000  # ~1 MB of animation: long runs get fewer frames per second
ARROW_M_PER_N = 0.02
CONTACT_N_PER_M = 1.0 / ARROW_M_PER_N  # the contact force arrows, as long per newton as the push arrow
CONTACT_THRESHOLD_N = 0.5  # contact forces below this are not drawn
CONTACT_RGBA = Rgba(
    1.0, 0.45, 0.0, 1.0
)  # the contact force arrows: orange (Drake's default green is the measured path's)
PATH_SCALE = 100.0
PATH_RADIUS_M = 0.0045  # the measured path's; the theoretical one's is 1.7 times that
PATH_DASH_M = 0.02
GHOST_SHRINK = 0.97  # the ghost inside the arm where they coincide
BODY_PAD_M = 0.1  # framed around each body origin
VIEW_DIRECTION = np.array([0.55, -0.75, 0.35])  # from the target to the camera: front left, above
FIELD_OF_VIEW_RAD = np.radians(75.0)  # Meshcat's default camera (vertical)
FULL_SCALES_RAD = (0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0)


class _DropListening(logging.Filter):
    def filter(self, record: logging.LogRecord) -> bool:
        return not record.getMessage().startswith("Meshcat listening for connections")


def quiet_meshcat(*args, **kwargs) -> Meshcat:
    """`Meshcat(*args, **kwargs)` without the "Meshcat listening for connections at http://…"
    record (Drake's logger "drake", INFO) its constructor logs; the filter is removed after."""
    logger, drop = logging.getLogger("drake"), _DropListening()
    logger.addFilter(drop)
    try:
        return Meshcat(*args, **kwargs)
    finally:
        logger.removeFilter(drop)


class PushArrowVisualizer(LeafSystem):
    """Live view: draws the push arrow in Meshcat at the visualizer's rate (input `force_W`, N,
    and the plant's `body_poses`)."""

    def __init__(self, meshcat: Meshcat, arm, point_L, period_s: float = 1 / 32, m_per_N: float = ARROW_M_PER_N):
        super().__init__()
        self._meshcat, self._m_per_N = meshcat, m_per_N
        self._body = int(arm.last_body.index())
        self._point = np.asarray(point_L, float)
        self._force_port = self.DeclareVectorInputPort("force_W", 3)
        self._poses_port = self.DeclareAbstractInputPort(
            "body_poses", AbstractValue.Make([RigidTransform()] * arm.plant.num_bodies())
        )
        scene.create_arrow(meshcat, "push")
        self.DeclarePeriodicPublishEvent(period_sec=period_s, offset_sec=0.0, publish=self._draw)

    def _draw(self, context):
        p_W = self._poses_port.Eval(context)[self._body].multiply(self._point)
        scene.set_arrow(self._meshcat, "push", p_W, self._force_port.Eval(context), m_per_N=self._m_per_N)


def add_visualization(*, builder, arm, meshcat: Meshcat, push_W, X_ref, scenario) -> dict:
    """Live visualization of a diagram being built: the arm, the push arrow (from the output port
    `push_W`, the total push force in W), the reference triad; with a contact world, the contact
    forces (Drake's `ContactVisualizer`, `CONTACT_N_PER_M` newtons per metre of arrow)."""
    visualizer = MeshcatVisualizer.AddToBuilder(
        builder, arm.scene_graph, meshcat, MeshcatVisualizerParams(role=Role.kIllustration)
    )
    point = scenario.pushes[0].point_m if scenario.pushes else [0.0, 0.0, 0.0]
    arrow = builder.AddNamedSystem("push_arrow", PushArrowVisualizer(meshcat, arm, point))
    builder.Connect(push_W, arrow.GetInputPort("force_W"))
    builder.Connect(arm.plant.get_body_poses_output_port(), arrow.GetInputPort("body_poses"))
    scene.create_triad(meshcat, "reference_pose", X_ref)
    parts = {"visualizer": visualizer, "push_arrow": arrow}
    if scenario.contact.enabled:  # the contact forces, Drake's ContactVisualizer on the plant's ContactResults
        params = ContactVisualizerParams()
        params.newtons_per_meter, params.force_threshold = CONTACT_N_PER_M, CONTACT_THRESHOLD_N
        params.color = CONTACT_RGBA
        parts["contact_visualizer"] = ContactVisualizer.AddToBuilder(builder, arm.plant, meshcat, params)
    return parts


# The joint readout: one bar per joint, side by side, on a light panel whose edges are ±full rad.
BAR_PITCH_M, BAR_WIDTH_M, READOUT_HALF_HEIGHT_M = 0.05, 0.032, 0.15


def readout_width(n: int) -> float:
    """The width (m) of the joint readout of n bars."""
    return n * BAR_PITCH_M


def create_readout(meshcat: Meshcat, path: str, n: int, X_WR: RigidTransform) -> None:
    """n bars "{path}/q1" … "{path}/qn" along R's x (left to right), z up, on a panel behind
    them (+y); their zero at R's origin height, drawn as a line."""
    width = readout_width(n)
    meshcat.SetObject(f"{path}/panel", Box(width + 0.02, 0.002, 2 * READOUT_HALF_HEIGHT_M), Rgba(1, 1, 1, 0.8))
    meshcat.SetTransform(f"{path}/panel", RigidTransform([width / 2 - BAR_PITCH_M / 2, 0.012, 0.0]))
    meshcat.SetObject(f"{path}/zero", Box(width + 0.02, 0.006, 0.004), Rgba(0.1, 0.1, 0.1, 1.0))
    meshcat.SetTransform(f"{path}/zero", RigidTransform([width / 2 - BAR_PITCH_M / 2, 0.0, 0.0]))
    for j in range(n):
        # A unit-high box standing on the zero line; the readout scales "bar" (one track per joint).
        meshcat.SetObject(f"{path}/q{j + 1}/bar/box", Box(BAR_WIDTH_M, 0.01, 1.0), scene.READOUT_RGBA)
        meshcat.SetTransform(f"{path}/q{j + 1}/bar/box", RigidTransform([0.0, 0.0, 0.5]))
        meshcat.SetTransform(f"{path}/q{j + 1}", RigidTransform([j * BAR_PITCH_M, 0.0, 0.0]))
    meshcat.SetTransform(path, X_WR)


def set_readout(meshcat: Meshcat, path: str, dq, full_rad: float, time=None) -> None:
    """Bar j up (q_j > q0_j) or down (a negative scale), READOUT_HALF_HEIGHT_M at ±full_rad."""
    kwargs = {} if time is None else {"time_in_recording": time}
    for j, value in enumerate(np.clip(np.asarray(dq) / full_rad, -1.0, 1.0) * READOUT_HALF_HEIGHT_M):
        height = float(np.copysign(max(abs(value), 1e-4), value))
        meshcat.SetProperty(f"{path}/q{j + 1}/bar", "scale", [1.0, 1.0, height], **kwargs)


def _interpolate(t_s, values, times):
    return np.stack([np.interp(times, t_s, values[:, j]) for j in range(values.shape[1])], axis=1)


def _view_axes() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(right, up, back) of the camera: back points from the target to the camera."""
    back = VIEW_DIRECTION / np.linalg.norm(VIEW_DIRECTION)
    right = np.cross([0.0, 0.0, 1.0], back)
    right /= np.linalg.norm(right)
    return right, np.cross(back, right), back


def frame_camera(meshcat: Meshcat, points, aspect: float = 4 / 3) -> None:
    """Look from VIEW_DIRECTION at the centre of `points` (k×3, W), from just far enough that
    they fit the lower 85 % of a 4:3 view (the caption is at the top; wider windows show more
    at the sides)."""
    right, up, back = _view_axes()
    target = 0.5 * (points.min(axis=0) + points.max(axis=0))
    d = points - target
    tan_v = np.tan(FIELD_OF_VIEW_RAD / 2)
    fit = np.maximum(np.abs(d @ right) / (aspect * tan_v), np.abs(d @ up) / (0.85 * tan_v))
    distance = 1.05 * max(float(np.max(d @ back + fit)), 0.3)
    shift = 0.1 * distance * tan_v * up  # camera and target up: the scene moves down
    meshcat.SetCameraPose(camera_in_world=target + distance * back + shift, target_in_world=target + shift)


def _full_scale(dq) -> float:
    """The readout's full scale (rad): the smallest of FULL_SCALES_RAD at least max |q − q0|."""
    peak = float(np.abs(dq).max()) if dq.size else 0.0
    return next((s for s in FULL_SCALES_RAD if s >= peak), FULL_SCALES_RAD[-1])


def _hex(rgba) -> str:
    return "#" + "".join(f"{round(255 * c):02x}" for c in (rgba.r(), rgba.g(), rgba.b()))


def _caption(html: str, name: str, n: int, *, path_scale: float, m_per_N: float, full_rad: float) -> str:
    """The HTML with a caption over the top left of the scene (and as its title): what the
    colours are, the paths' magnification, the arrow's and the readout's scales."""
    items = [
        (scene.THEORETICAL_RGBA, "theoretical (q_d), dashed"),
        (scene.MEASURED_RGBA, "measured"),
        (scene.PUSH_RGBA, f"arrow: push, {m_per_N:g} m/N"),
        (scene.GHOST_RGBA, "ghost: start configuration"),
        (scene.READOUT_RGBA, f"bars: q − q0 of q1…q{n}, left to right, panel edge ±{full_rad:g} rad"),
    ]
    head = f"{name}: tool paths magnified ×{path_scale:g} about the start tool point"
    legend = " ".join(
        f'<span style="white-space:nowrap"><span style="color:{_hex(c)}">&#9632;</span> {html_text.escape(t)}</span>'
        for c, t in items
    )
    div = (
        '<div id="kernel-drake-caption" style="position:fixed;left:8px;top:8px;max-width:66%;z-index:10;'
        "font:13px/1.4 sans-serif;background:rgba(255,255,255,0.85);padding:4px 8px;border-radius:4px;"
        f'pointer-events:none">{html_text.escape(head)}<br>{legend}</div>'
    )
    title = html_text.escape(f"{head}; " + "; ".join(t for _, t in items))

    def ascii_only(text: str) -> str:  # ×, −, … as character references
        return text.encode("ascii", "xmlcharrefreplace").decode("ascii")

    html = html.replace("<title>Drake MeshCat</title>", f"<title>{ascii_only(title)}</title>", 1)
    return html.replace("<body>", "<body>\n" + ascii_only(div), 1)


def _body_poses(arm, plant_context, bodies, q) -> dict:
    """{body index: [X_WB for each configuration in q]}."""
    poses = {int(b.index()): [] for b in bodies}
    for q_i in q:
        arm.plant.SetPositions(plant_context, *arm.instance_args, q_i)
        for body in bodies:
            poses[int(body.index())].append(arm.plant.EvalBodyPoseInWorld(plant_context, body))
    return poses


def _layout(arm, poses: dict, paths: dict, arrows, n: int) -> dict:
    """Where things go: the readout beside the arm, the floor under the base, the points the
    camera frames (the arm over the run, padded, the paths and arrows near it, the readout)."""
    arm_points = np.array([X.translation() for track in poses.values() for X in track])
    pads = BODY_PAD_M * np.concatenate([np.eye(3), -np.eye(3)])
    padded = (arm_points[:, None, :] + pads[None]).reshape(-1, 3)
    low, high = padded.min(axis=0), padded.max(axis=0)
    margin = 0.5 * (high - low).max()
    extra = np.concatenate([*paths.values(), arrows])
    points = np.concatenate([padded, extra[np.all((extra > low - margin) & (extra < high + margin), axis=1)]])
    X_WR = _readout_pose(points, n)
    w, h = readout_width(n), READOUT_HALF_HEIGHT_M
    corners = [X_WR.multiply([x, 0.0, z]) for x in (-BAR_PITCH_M, w) for z in (-h, h)]
    base = arm.base_frame.CalcPoseInWorld(arm.plant.CreateDefaultContext()).translation()
    reach = np.linalg.norm(arm_points[:, :2] - base[:2], axis=1).max()
    return {
        "readout": X_WR,
        "floor_half_size": max(0.5, np.ceil((reach + 0.2) / 0.1) * 0.1),
        "base": base,
        "frame": np.concatenate([points, np.array(corners), [base]]),
    }


def _readout_pose(points, n: int) -> RigidTransform:
    """The readout stands left of the points (as the camera sees them), facing the camera, its
    zero line at their middle height."""
    right, _, _ = _view_axes()
    centre = 0.5 * (points.min(axis=0) + points.max(axis=0))
    left = np.min((points - centre) @ right)
    facing = np.column_stack([right, np.cross([0.0, 0.0, 1.0], right), [0.0, 0.0, 1.0]])
    return RigidTransform(RotationMatrix(facing), centre + (left - 0.15 - readout_width(n)) * right)


def _draw_scene(meshcat: Meshcat, replay: dict) -> None:
    """Every object, before the recording starts."""
    visuals, poses, layout = replay["visuals"], replay["poses"], replay["layout"]
    static = {i: track[0] for i, track in poses.items() if all(X.IsExactlyEqualTo(track[0]) for X in track)}
    floor = layout["base"].copy()
    if static:
        floor[2] = min(floor[2], scene.lowest_point(visuals, static))
    scene.create_floor(meshcat, "floor", floor, layout["floor_half_size"])
    scene.draw_arm(meshcat, "ghost", visuals, scene.GHOST_RGBA, shrink=GHOST_SHRINK)
    scene.draw_arm(meshcat, "arm", visuals)
    for i, track in poses.items():
        name = replay["names"][i]
        meshcat.SetTransform(f"ghost/{name}", replay["ghost"][i][0])
        meshcat.SetTransform(f"arm/{name}", track[0])
    scene.create_triad(meshcat, "reference_pose", replay["X_ref"])
    # The theoretical path dashed and thicker: where the two coincide, both show.
    for kind, rgba, radius, dash in (
        ("theoretical", scene.THEORETICAL_RGBA, 1.7 * PATH_RADIUS_M, PATH_DASH_M),
        ("measured", scene.MEASURED_RGBA, PATH_RADIUS_M, None),
    ):
        scene.create_tube(meshcat, f"path/{kind}", replay["paths"][kind], radius, rgba, dash)
        meshcat.SetObject(f"path/{kind}/now", Sphere(2.5 * PATH_RADIUS_M), rgba)
        meshcat.SetTransform(f"path/{kind}/now", RigidTransform(replay["markers"][kind][0]))
    scene.create_arrow(meshcat, "push")
    create_readout(meshcat, "joint_readout", len(replay["dq"][0]), layout["readout"])
    set_readout(meshcat, "joint_readout", replay["dq"][0], replay["full_rad"])


def _animate(meshcat: Meshcat, replay: dict, m_per_N: float) -> None:
    """The recording: the moving bodies, the markers, the arrow and the readout at each frame."""
    poses, names = replay["poses"], replay["names"]
    moving = [i for i, track in poses.items() if not all(X.IsExactlyEqualTo(track[0]) for X in track)]
    point_L, last = replay["point_L"], int(replay["last_body"].index())
    meshcat.StartRecording(frames_per_second=replay["fps"], set_visualizations_while_recording=False)
    for k, t in enumerate(replay["times"]):
        for i in moving:
            meshcat.SetTransform(f"arm/{names[i]}", poses[i][k], time_in_recording=t)
        for kind in ("theoretical", "measured"):
            meshcat.SetTransform(f"path/{kind}/now", RigidTransform(replay["markers"][kind][k]), time_in_recording=t)
        p_W = poses[last][k].multiply(point_L)
        scene.set_arrow(meshcat, "push", p_W, replay["force"][k], m_per_N=m_per_N, time=t)
        set_readout(meshcat, "joint_readout", replay["dq"][k], replay["full_rad"], time=t)
    meshcat.StopRecording()
    meshcat.PublishRecording()


def _replay(run, scenario, *, fps: float, path_scale: float, arrow_m_per_N: float) -> dict:
    """What a recording shows, from the run's logs: frame times, body poses, paths, readout."""
    builder = DiagramBuilder()
    arm = add_arm(builder=builder, **scenario.arm.model_arguments())
    diagram = builder.Build()
    plant_context = arm.plant.GetMyMutableContextFromRoot(diagram.CreateDefaultContext())
    visuals = scene.arm_visuals(arm)
    bodies = {int(b.index()): b for b in [*(v.body for v in visuals), arm.last_body]}
    # Keys per frame, at most: each body's position and orientation, the markers', the arrow's, the bars'.
    keys = 2 * len(bodies) + 4 + 5 + arm.n
    fps = min(fps, MAX_ANIMATION_KEYS / keys / max(float(run.t_s[-1]), 1e-9))
    times = np.arange(0.0, run.t_s[-1] + 1e-9, 1.0 / fps)
    q = _interpolate(run.t_s, run.q_rad, times)
    X_ref = arm.tool_pose(run.q_rad[0])
    p_ref = X_ref.translation()
    paths = {k: p_ref + path_scale * (run.tool_position_m[k] - p_ref) for k in ("theoretical", "measured")}
    dq = q - run.q_rad[0]
    replay = {
        "visuals": visuals, "names": {i: b.name() for i, b in bodies.items()}, "fps": fps,
        "times": times, "poses": _body_poses(arm, plant_context, bodies.values(), q),
        "ghost": _body_poses(arm, plant_context, bodies.values(), run.q_rad[:1]), "X_ref": X_ref,
        "paths": paths, "markers": {k: _interpolate(run.t_s, v, times) for k, v in paths.items()},
        "force": _interpolate(run.t_s, run.push_W_N, times), "dq": dq, "full_rad": _full_scale(dq),
        "point_L": np.asarray(scenario.pushes[0].point_m if scenario.pushes else [0.0, 0.0, 0.0]),
        "last_body": arm.last_body,
    }  # fmt: skip
    last = replay["poses"][int(arm.last_body.index())]
    tips = np.array([X.multiply(replay["point_L"]) for X in last])
    magnitude = np.linalg.norm(replay["force"], axis=1, keepdims=True)
    arrows = np.concatenate([tips, tips - replay["force"] * (arrow_m_per_N + 0.03 / np.maximum(magnitude, 1e-9))])
    replay["layout"] = _layout(arm, replay["poses"], paths, arrows, q.shape[1])
    return replay


def record_run(
    run,
    scenario,
    meshcat: Meshcat,
    *,
    fps: float = FRAMES_PER_SECOND,
    path_scale: float = PATH_SCALE,
    arrow_m_per_N: float = ARROW_M_PER_N,
) -> str:
    """Replay `run` (a `kernel_drake.sim.results.Run` of `scenario`) into a Meshcat recording; returns
    the standalone HTML. The meshcat scene is cleared first. `path_scale`: the tool paths'
    magnification about the start tool point; `arrow_m_per_N`: the push arrow's length per N;
    `fps`: frames per second (fewer where the animation would exceed MAX_ANIMATION_KEYS)."""
    meshcat.Delete()
    meshcat.DeleteRecording()
    replay = _replay(run, scenario, fps=fps, path_scale=path_scale, arrow_m_per_N=arrow_m_per_N)
    _draw_scene(meshcat, replay)
    frame_camera(meshcat, replay["layout"]["frame"])
    _animate(meshcat, replay, arrow_m_per_N)
    n = len(run.joint_names)
    return _caption(
        meshcat.StaticHtml(), run.name, n, path_scale=path_scale, m_per_N=arrow_m_per_N, full_rad=replay["full_rad"]
    )


def write_recording(path, run, scenario, meshcat: Meshcat | None = None, **options) -> Path:
    """Record `run` and write the standalone HTML to `path` (atomically); `options` are those of
    `record_run` (`path_scale`, `arrow_m_per_N`, `fps`). Without a meshcat, a `quiet_meshcat()`."""
    meshcat = meshcat or quiet_meshcat()
    html = record_run(run, scenario, meshcat, **options)
    return write_file(path, lambda p: p.write_text(html, encoding="utf-8"))
