"""Drilling drawn: its figures and its recording.

The figures (PNG): thrust and torque against depth, tilt and lateral deviation against depth, the
tip's lead over the commanded depth around the breakthrough, the feed's orientation drift against
the re-anchoring period. One line per method, one figure per hardware; the layers shaded.

The recording (`write_drill_recording`): a drilling run as a standalone 3-D recording (the replay
of `kernel_drake.viz.recording`, from the run's logs), with what drilling adds:

* the layered block along the hole's axis, cut away: the half towards the camera translucent, the
  far half opaque (cortical ivory, cancellous tan), so the drill's tip is visible inside;
* the drill: the last link drawn as a slim spindle with a bit of the scenario's diameter whose tip
  is the tool point (the model's own 40 mm link would hide a 2.5 mm hole), in the arm and the ghost;
* the arrow: the drilling force on the tip (thrust along the drill's axis plus the lateral force,
  from the `drilling` log), `arrow_m_per_N` long per newton, pointing at the tip;
* the camera close to the block, from the side (`CAMERA_UP`, looking a little along the feed), `CAMERA_M`
  away; the tool paths, their markers, the reference triad and the joint readout hidden (their
  tubes, 5-8 mm thick, would cover a 2.5 mm bit; a 14 mm feed magnified ×100 would leave the scene).
"""

import dataclasses
import html as html_text

import numpy as np
from matplotlib.figure import Figure
from pydrake.geometry import Box, Cylinder, Meshcat, Rgba
from pydrake.math import RigidTransform, RotationMatrix

from kernel_drake.outputs import write_file
from kernel_drake.systems.drilling import COLUMNS, CuttingLaw
from kernel_drake.systems.pushes import PushConfig
from kernel_drake.viz import recording as rec
from kernel_drake.viz.plots import goal_line, save

LAYER_SHADES = {"cortical": "0.82", "cancellous": "0.93", "explicit": "0.88"}
STYLES = ("-", "--", ":", "-.")  # lines that coincide (methods that hold alike) stay visible


def _label(result) -> str:
    return f"{result['method']} ({result['hardware']})"


def _shade_layers(ax, scenario) -> None:
    law = CuttingLaw(scenario.drilling)
    for layer, top, bottom in zip(scenario.drilling.layers, law.top_m, law.bottom_m):
        ax.axvspan(1e3 * top, 1e3 * bottom, color=LAYER_SHADES[layer.material], zorder=0, lw=0)
        ax.text(1e3 * 0.5 * (top + bottom), 1.0, layer.material, transform=ax.get_xaxis_transform(),
                ha="center", va="bottom", fontsize=8)  # fmt: skip


def _depth_panels(results, scenario, path, panels, title) -> None:
    """Panels of (key, scale, ylabel, goal) against the tip's depth (mm)."""
    fig = Figure(figsize=(8, 3.0 * len(panels)), layout="constrained")
    axes = fig.subplots(len(panels), 1, sharex=True)
    for ax, (key, scale, ylabel, goal) in zip(np.atleast_1d(axes), panels):
        _shade_layers(ax, scenario)
        for i, result in enumerate(results):
            p = result["profile"]
            ax.plot(1e3 * p["depth_m"], scale * p[key], STYLES[i % len(STYLES)], label=_label(result), lw=1.4)
        if goal is not None:
            goal_line(ax, goal, f"goal ≤ {goal:g}")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
    ax.set_xlabel("tool-point depth below the surface (mm)")
    ax.set_xlim(-0.5, 1e3 * (scenario.drilling.stack_m + scenario.drilling.overtravel_m) + 0.5)
    np.atleast_1d(axes)[0].legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    fig.suptitle(title)
    save(fig, path)


def plot_forces(results, scenario, path, *, hardware="ideal") -> None:
    """Plot the thrust (N) and the cutting torque (N·mm) against the tool point's depth (mm); saved to `path`."""
    _depth_panels(results, scenario, path, [("thrust_N", 1.0, "thrust (N)", None),
                                            ("torque_Nm", 1e3, "cutting torque (N·mm)", None)],
                  f"Drilling resistance against depth ({hardware} hardware)")  # fmt: skip


def plot_deviation(results, scenario, path, *, hardware="ideal") -> None:
    """Plot the tool-axis tilt (mrad) and the lateral tip deviation (mm) against the tool point's depth (mm), with
    the goals; saved to `path`."""
    _depth_panels(results, scenario, path, [("tilt_rad", 1e3, "tool-axis tilt (mrad)", 5.0),
                                            ("lateral_m", 1e3, "lateral tip deviation (mm)", 0.5)],
                  f"The drill's axis and lateral position against depth (measured, {hardware} hardware)")  # fmt: skip


def plot_breakthrough(results, path, *, hardware="ideal") -> None:
    """The tip's lead over the commanded depth (mm) against time from the breakthrough."""
    fig = Figure(figsize=(8, 3.6), layout="constrained")
    ax = fig.subplots()
    for i, result in enumerate(results):
        p, t_b = result["profile"], result["metrics"]["breakthrough_s"]
        if t_b is not None:
            ax.plot(p["t_s"] - t_b, 1e3 * p["lead_m"], STYLES[i % len(STYLES)], label=_label(result), lw=1.4)
    ax.axvline(0.0, color="k", lw=0.8)
    ax.set_xlim(-3.0, None)
    goal_line(ax, 2.0, "goal: plunge ≤ 2 mm")  # an arrow at the edge when the plunge is far smaller
    ax.set_xlabel("time from the breakthrough of the last layer (s)")
    ax.set_ylabel("tip depth − commanded depth (mm)")
    ax.grid(alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    else:
        ax.text(0.5, 0.5, "no run broke through the last layer", transform=ax.transAxes, ha="center")
    ax.set_title(f"Breakthrough: the tip's lead over the commanded depth (negative: lag; {hardware} hardware)",
                 fontsize=10)  # fmt: skip
    save(fig, path)


def plot_drift(drift: dict, path) -> None:
    """drift: {label: rows of `drill_report.feed_drift`}."""
    fig = Figure(figsize=(6, 4), layout="constrained")
    ax = fig.subplots()
    for label, rows in drift.items():
        T = [r["period_s"] for r in rows]
        ax.loglog(T, [1e3 * r["max_orientation_rad"] for r in rows], "o-", label=label)
    ax.set_xlabel("re-anchoring period T (s)")
    ax.set_ylabel("max theoretical orientation error (mrad)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    ax.set_title("The feed's orientation drift against T (planned anchors)")
    save(fig, path)


ARROW_M_PER_N = 0.0015
BLOCK_HALF_WIDTH_M = 0.02
LAYER_RGBA = {"cortical": (0.93, 0.90, 0.78), "cancellous": (0.80, 0.55, 0.40), "explicit": (0.6, 0.6, 0.7)}
FRONT_ALPHA = 0.12
BIT_LENGTH_M = 0.03
BIT_RGBA = Rgba(0.55, 0.57, 0.62, 1.0)
SPINDLE_RGBA = Rgba(0.95, 0.55, 0.10, 1.0)
SPINDLE_RADIUS_M = 0.012
CAMERA_M = 0.13  # from the middle of the stack
CAMERA_UP = np.array([0.0, -1.0, 0.6])  # the camera's side of the hole (made perpendicular to the axis)
CAMERA_BACK = 0.35  # and this much back along the axis, towards the arm
HIDDEN = ("reference_pose", "path", "joint_readout")


def _force_W(run) -> np.ndarray:
    log = run.extra_logs["drilling"]
    first = COLUMNS.index("force_x_N")
    force = np.zeros_like(run.push_W_N)
    k = min(len(force), len(log))
    force[:k] = log[:k, first : first + 3]
    return force


def _hole_frame(X_start) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(a, c, b): the hole's axis, the unit perpendicular towards the camera, a × c."""
    a = X_start.rotation().matrix()[:, 0]
    c = CAMERA_UP - (CAMERA_UP @ a) * a
    c /= np.linalg.norm(c)
    return a, c, np.cross(a, c)


def _set_camera(meshcat: Meshcat, scenario, X_start) -> None:
    a, c, _ = _hole_frame(X_start)
    d = scenario.drilling
    target = X_start.translation() + (d.standoff_m + 0.5 * d.stack_m) * a
    back = c - CAMERA_BACK * a
    meshcat.SetCameraPose(camera_in_world=target + CAMERA_M * back / np.linalg.norm(back), target_in_world=target)


def _caption(html: str, name: str, m_per_N: float) -> str:
    """A caption over the scene (and the title): what the objects are."""
    text = (f"{name}: the drill (grey bit, orange spindle: link 7 as drawn here) in the block, cut away (near half "
            f"translucent; ivory cortical, tan cancellous bone); magenta arrow: the drilling force on the tip "
            f"(thrust + lateral), {m_per_N:g} m/N; yellow: the start configuration")  # fmt: skip
    div = ('<div id="kernel-drake-caption" style="position:fixed;left:8px;top:8px;max-width:66%;z-index:10;'
           "font:13px/1.4 sans-serif;background:rgba(255,255,255,0.85);padding:4px 8px;border-radius:4px;"
           f'pointer-events:none">{html_text.escape(text)}</div>')  # fmt: skip
    html = html.replace("<title>Drake MeshCat</title>", f"<title>{html_text.escape(text)}</title>", 1)
    return html.replace("<body>", "<body>\n" + div, 1).encode("ascii", "xmlcharrefreplace").decode("ascii")


def _draw_block(meshcat: Meshcat, scenario, X_start) -> None:
    """The layers, cut away."""
    d, law = scenario.drilling, CuttingLaw(scenario.drilling)
    a, c, b = _hole_frame(X_start)
    R = RotationMatrix(np.column_stack([a, c, b]))
    surface = X_start.translation() + d.standoff_m * a
    w = BLOCK_HALF_WIDTH_M
    for i, (layer, top, bottom) in enumerate(zip(d.layers, law.top_m, law.bottom_m)):
        centre = surface + 0.5 * (top + bottom) * a
        for half, sign, alpha in (("far", -1.0, 1.0), ("near", 1.0, FRONT_ALPHA)):
            path = f"block/layer{i}/{half}"
            meshcat.SetObject(path, Box(bottom - top, w, 2 * w), Rgba(*LAYER_RGBA[layer.material], alpha))
            meshcat.SetTransform(path, RigidTransform(R, centre + sign * 0.5 * w * c))


def _draw_drill(meshcat: Meshcat, replay: dict, arm, diameter_m: float) -> None:
    """Hide the last link's own visuals (arm and ghost) and draw a spindle and the bit on it."""
    last = arm.last_body
    for prefix in ("arm", "ghost"):
        for i, v in enumerate(replay["visuals"]):
            if v.body.index() == last.index():
                meshcat.SetProperty(f"{prefix}/{last.name()}/{i}", "visible", False)
        X_BT = arm.tool_frame.GetFixedPoseInBodyFrame()
        along_x = RotationMatrix.MakeYRotation(np.pi / 2)  # a cylinder's z onto the tool's x
        spindle = np.linalg.norm(X_BT.translation()) - BIT_LENGTH_M
        meshcat.SetObject(f"{prefix}/{last.name()}/spindle", Cylinder(SPINDLE_RADIUS_M, spindle), SPINDLE_RGBA)
        meshcat.SetTransform(f"{prefix}/{last.name()}/spindle",
                             X_BT.multiply(RigidTransform(along_x, [-BIT_LENGTH_M - spindle / 2, 0, 0])))  # fmt: skip
        meshcat.SetObject(f"{prefix}/{last.name()}/bit", Cylinder(diameter_m / 2, BIT_LENGTH_M), BIT_RGBA)
        meshcat.SetTransform(f"{prefix}/{last.name()}/bit",
                             X_BT.multiply(RigidTransform(along_x, [-BIT_LENGTH_M / 2, 0, 0])))  # fmt: skip


def record_drilling(run, scenario, meshcat: Meshcat, *, arm, arrow_m_per_N: float = ARROW_M_PER_N,
                    fps: float = rec.FRAMES_PER_SECOND) -> str:  # fmt: skip
    """Replay a drilling `run` of `scenario` into `meshcat`; returns the standalone HTML. `arm`: an
    `Arm` of the scenario's model (for the tool frame)."""
    point = arm.tool_frame.GetFixedPoseInBodyFrame().translation().tolist()
    shown = dataclasses.replace(run, push_W_N=_force_W(run))
    staged = dataclasses.replace(scenario, pushes=[PushConfig(point_m=point)])
    meshcat.Delete()
    meshcat.DeleteRecording()
    replay = rec._replay(shown, staged, fps=fps, path_scale=1.0, arrow_m_per_N=arrow_m_per_N)
    rec._draw_scene(meshcat, replay)
    for path in HIDDEN:
        meshcat.SetProperty(path, "visible", False)
    X_start = arm.tool_pose(run.q_rad[0])
    _draw_block(meshcat, scenario, X_start)
    _draw_drill(meshcat, replay, arm, scenario.drilling.diameter_m)
    _set_camera(meshcat, scenario, X_start)
    rec._animate(meshcat, replay, arrow_m_per_N)
    return _caption(meshcat.StaticHtml(), run.name, arrow_m_per_N)


def write_drill_recording(path, run, scenario, *, arm, meshcat: Meshcat | None = None, **options):
    """Record a drilling run and write the HTML to `path` (atomically)."""
    html = record_drilling(run, scenario, meshcat or rec.quiet_meshcat(), arm=arm, **options)
    return write_file(path, lambda p: p.write_text(html, encoding="utf-8"))
