"""Contact tasks drawn: one figure per scenario (PNG) from its profile
(`kernel_drake.experiments.contact.contact_profile`): the normal force (the plant's contact
results) against the desired, with the contact instant, the loss of force and the breakthrough
marked; the tangential deviation of the tool point from its commanded path and the orientation
deviation; the smallest torque margin over the joints.

A contact recording (`kernel_drake.experiments.contact.record_contact`, a live simulation with Meshcat:
the arm, the contact bodies, the tool's tip and Drake's `ContactVisualizer`) gains, drawn here once
the simulation has run (static objects: a recording keeps them beside its animation):

* the ghost of the start posture ("ghost/<body>"): the arm's illustration geometry at q0, translucent
  yellow (`recording_scene.GHOST_RGBA`), a little smaller than the arm where they coincide;
* the magnified tool path: the commanded path of the tool point as a dashed blue tube ("path/commanded")
  and the measured tool point as a green tube ("path/measured") whose deviation from the commanded path,
  across the surface normal, is magnified `path_scale` times (default `CONTACT_PATH_SCALE`), both at
  the measured depth along the normal; a caption over the scene states the factor.
"""

import html as html_text

import numpy as np
from matplotlib.figure import Figure
from pydrake.geometry import Meshcat
from pydrake.systems.framework import DiagramBuilder

from kernel_drake.robot.arm import add_arm
from kernel_drake.viz import recording_scene as scene
from kernel_drake.viz.plots import save
from kernel_drake.viz.recording import CONTACT_RGBA, GHOST_SHRINK

CONTACT_PATH_SCALE = 100.0  # the tool path's deviation across the normal, magnified (0.1 mm → 10 mm)
PATH_RADIUS_M = 0.002  # the measured path's tube; the commanded one's is 1.7 times that, dashed
PATH_DASH_M = 0.008
TOOL_VIEW_DISTANCE_M = 0.2  # the camera from the paths' centre, beyond their extent
VIEW_TILT = 0.7  # the view's direction: the normal plus this much across the path


def _mark(ax, profile) -> None:
    """Vertical lines at the contact instant, the breakthrough and the loss of force (when they happen)."""
    for key, label, color in (("t_c_s", "contact", "0.5"), ("broke_s", "gave way", "tab:red"),
                              ("lost_s", "force lost", "tab:purple")):  # fmt: skip
        if profile[key] >= 0:
            ax.axvline(profile[key], color=color, ls=":", lw=1, label=label)


def plot_contact(profile: dict, path, *, title: str) -> None:
    """The three panels of the module docstring against time, saved as a PNG at `path`."""
    fig = Figure(figsize=(8, 8), layout="constrained")
    force, deviation, margin = fig.subplots(3, 1, sharex=True)
    t = profile["t_s"]
    force.plot(t, profile["desired_N"], "k--", lw=1.2, label="desired")
    force.plot(t, profile["force_N"], lw=1.4, label="normal force (ContactResults)")
    _mark(force, profile)
    force.set_ylabel("normal force (N)")
    force.legend(fontsize=8, loc="best")
    deviation.plot(t, 1e3 * profile["tangential_m"], lw=1.4, label="tangential (mm, from the commanded path)")
    deviation.plot(t, 1e3 * profile["orientation_rad"], lw=1.4, label="orientation (mrad)")
    _mark(deviation, profile)
    deviation.set_ylabel("deviation (mm, mrad)")
    deviation.legend(fontsize=8, loc="best")
    margin.plot(t, profile["torque_margin"].min(axis=1), lw=1.4, label="smallest over the joints")
    margin.set_ylim(0.0, 1.05)
    margin.set_ylabel("torque margin 1 − |τ|/τ_max")
    margin.set_xlabel("time (s)")
    margin.legend(fontsize=8, loc="lower left")
    for ax in (force, deviation, margin):
        ax.grid(alpha=0.3)
    fig.suptitle(title)
    save(fig, path)


def draw_start_ghost(meshcat: Meshcat, model_arguments: dict, q0_rad) -> int:
    """The arm (`add_arm`'s keyword arguments: `ArmConfig.model_arguments`) at q0 as a translucent
    ghost, "ghost/<body name>/<i>"; returns how many visuals it drew."""
    builder = DiagramBuilder()
    arm = add_arm(builder=builder, **model_arguments)
    diagram = builder.Build()
    context = arm.plant.GetMyMutableContextFromRoot(diagram.CreateDefaultContext())
    arm.plant.SetPositions(context, np.asarray(q0_rad, float))
    visuals = scene.arm_visuals(arm)
    scene.draw_arm(meshcat, "ghost", visuals, scene.GHOST_RGBA, shrink=GHOST_SHRINK)
    for body in {v.body.name(): v.body for v in visuals}.values():
        meshcat.SetTransform(f"ghost/{body.name()}", arm.plant.EvalBodyPoseInWorld(context, body))
    return len(visuals)


def magnified_path_W(measured_W, commanded_W, normal_W, scale: float) -> tuple[np.ndarray, np.ndarray]:
    """(commanded, measured) as drawn (rows, m, W): each at the measured depth along the unit normal,
    the measured one's deviation across the normal magnified `scale` times."""
    measured, commanded = np.asarray(measured_W, float), np.asarray(commanded_W, float)
    a = np.asarray(normal_W, float) / np.linalg.norm(normal_W)
    deviation = measured - commanded
    along = np.outer(deviation @ a, a)
    return commanded + along, commanded + along + scale * (deviation - along)


def draw_magnified_path(meshcat: Meshcat, measured_W, commanded_W, normal_W, scale: float = CONTACT_PATH_SCALE):
    """The two paths of the module docstring as tubes, "path/commanded" (dashed) and "path/measured";
    the camera on them (`view_tool_path`)."""
    commanded, measured = magnified_path_W(measured_W, commanded_W, normal_W, scale)
    scene.create_tube(meshcat, "path/commanded", commanded, 1.7 * PATH_RADIUS_M, scene.THEORETICAL_RGBA, PATH_DASH_M)
    scene.create_tube(meshcat, "path/measured", measured, PATH_RADIUS_M, scene.MEASURED_RGBA)
    view_tool_path(meshcat, np.concatenate([commanded, measured]), normal_W)


def view_tool_path(meshcat: Meshcat, points_W, normal_W) -> None:
    """Look at the paths' centre through the (translucent) surface, from beyond it along the normal
    a_W, tilted across the path (`VIEW_TILT`; up for a path without extent) so that the tool does not
    hide it, from `TOOL_VIEW_DISTANCE_M` beyond the paths' extent; Meshcat's world axes hidden."""
    a = np.asarray(normal_W, float) / np.linalg.norm(normal_W)
    points = np.asarray(points_W, float)
    span = points[np.argmax(np.linalg.norm(points - points[0], axis=1))] - points[0]
    tilt = np.cross(a, span) if np.linalg.norm(span) > 1e-3 else np.array([0.0, 0.0, 1.0])
    tilt = tilt - (tilt @ a) * a
    tilt = tilt / np.linalg.norm(tilt) if np.linalg.norm(tilt) > 1e-9 else np.cross(a, [1.0, 0.0, 0.0])
    tilt = -tilt if tilt[2] < 0 else tilt
    back = a + VIEW_TILT * tilt
    target = 0.5 * (points.min(axis=0) + points.max(axis=0))
    distance = TOOL_VIEW_DISTANCE_M + float(np.ptp(points, axis=0).max())
    meshcat.SetCameraPose(camera_in_world=target + distance * back / np.linalg.norm(back), target_in_world=target)
    meshcat.SetProperty("/Axes", "visible", False)


def contact_caption(html: str, name: str, *, scale: float, contact_m_per_N: float) -> str:
    """The recording's HTML with a caption over the scene (and as its title): the ghost, the paths'
    colours and magnification, the contact force arrows' scale."""
    head = f"{name}: tool path deviation from the commanded path magnified x{scale:g} (across the surface normal)"
    items = [(scene.THEORETICAL_RGBA, "commanded tool path"), (scene.MEASURED_RGBA, f"measured tool path, x{scale:g}"),
             (scene.GHOST_RGBA, "ghost: start posture"),
             (CONTACT_RGBA, f"contact force (Drake's ContactVisualizer), {contact_m_per_N:g} m/N")]  # fmt: skip
    spans = " ".join(
        f'<span style="white-space:nowrap"><span style="color:{_hex(c)}">&#9632;</span> {html_text.escape(t)}</span>'
        for c, t in items
    )
    div = ('<div id="kernel-drake-caption" style="position:fixed;left:8px;top:8px;max-width:66%;z-index:10;'
           "font:13px/1.4 sans-serif;background:rgba(255,255,255,0.85);padding:4px 8px;border-radius:4px;"
           f'pointer-events:none">{html_text.escape(head)}<br>{spans}</div>')  # fmt: skip
    title = html_text.escape(f"{head}; " + "; ".join(t for _, t in items))
    html = html.replace("<title>Drake MeshCat</title>", f"<title>{title}</title>", 1)
    return html.replace("<body>", "<body>\n" + div, 1)


def _hex(rgba) -> str:
    """#rrggbb of an Rgba."""
    return "#" + "".join(f"{round(255 * c):02x}" for c in (rgba.r(), rgba.g(), rgba.b()))
