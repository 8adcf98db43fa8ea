"""Figures of a `kernel_drake.sim.results.Run`: the drawing every figure shares and the panels of the
paper's section 5, for any run (`kernel_drake.sim.builder.simulate(...)`, or one loaded back with
`Run.load("out/my_run")` from its `logs.npz`).

Each `*_figure` function returns a `matplotlib.figure.Figure` (no pyplot: drawing one changes
neither the user's backend nor pyplot's open figures); `save(fig, path)` writes it as a PNG, or use
`fig.savefig`. Time is on the x axis (s, `run.t_s`); every figure has one legend, outside the axes,
at its right; a pale gold band on every time panel is the push window (`shade_push`; the deviation
panel shows |push| itself); dotted vertical lines are the anchors (a new kernel trajectory begins, `run.anchor_times`;
not drawn beyond 20 of them). A solid line under a dashed one of the same colour is a measured
signal and its reference (the solid is drawn wide and pale, so both show where they coincide).

* `joints_figure(run, *, title, note="", desired_only=False, highlight=())`: joint angles from the
  start, q − q(0) (rad), measured solid and desired q_d dashed (only q_d with `desired_only`: the
  paper's Figs. 3, 4); the joints that move less than a tenth of the most-moving one again in a zoom
  panel at the right (mrad); without `desired_only` a panel of the tracking error q − q_d (mrad),
  the joints in `highlight` (0-based indices) drawn wider (Figs. 7, 13).
* `orientation_figure(curves, *, title, note="", deviation_of=None, marks=(), deviation_marks=())`:
  tool orientation error angles (rad, against the reference pose) of `curves`, each a `Curve`
  (a run's "measured" pose, of the plant, or "theoretical" one, of q_d through the model); with
  `deviation_of` (a run) a second panel of the angle between its measured and theoretical tool
  orientations (mrad) and, if the run was pushed, |push| (N, right axis) (Figs. 5, 8, 11, 14).
  `marks` and `deviation_marks` (`Mark`) are reference values (the paper's) drawn as dotted
  horizontal lines on the two panels; the deviation panel turns logarithmic when a mark and the
  data differ by more than `LOG_SCALE_RATIO`.
* `position_error_figure(run, *, kind, title, note="", marks=())`: the tool point's position error
  (mm, world frame W, against the reference pose) per axis, of the "measured" or "theoretical"
  pose, with reference marks (Fig. 6).
* `tool_position_figure(run, *, title, note="", paper_deviation=None)`: the tool position from
  the start per world axis (mm), measured solid and theoretical dashed, one panel per axis, each
  titled with the max |measured − theoretical| and, from `paper_deviation` ({"x": "1-2", ...},
  mm), the paper's; below them the difference measured − theoretical per axis (µm, mm from a
  millimetre), which the overlaid curves hide (Fig. 9).
* `sensor_figure(run, *, title, note="")`: the force/torque sensor's reading (`run.wrench_sensor`)
  in the sensor frame S: forces (N) and torques about the sensor origin (N·m), solid; beside it,
  dashed, the applied push expressed in S (`run.applied_wrench_S`: what an ideal sensor would read
  in static equilibrium), only if the run was pushed. S turns with the wrist, so a push fixed in
  the world changes its components in S along a kernel trajectory (Figs. 10, 12, 15).
* `goal_line(ax, value, label)`: a goal drawn without setting the axis scale: a dashed line inside
  the data's range, an arrow with its value at the panel's edge beyond it.
* `figure_set(run, out_dir, *, title=None)`: the figure set of the paper's Figs. 7-10 for any run,
  as PNG files (what `kernel-drake run FILE --plots` writes): its joints with q − q_d, its
  orientation error (measured, theoretical) and their deviation, its tool position per axis, its
  sensor reading with the applied push in the sensor frame. Titled with the run's name, without
  the paper's footnote; a run without a push gets no push curve.
* `methods_orientation`, `online_stability`, `singular_push` (`kernel_drake.viz.method_plots`): the
  figures of the experiments beyond the paper.
"""

from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

import matplotlib
import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from matplotlib.ticker import MaxNLocator

from kernel_drake.outputs import write_file
from kernel_drake.viz import plots

TAB10 = matplotlib.colormaps["tab10"].colors
AXES = ("x", "y", "z")
DPI = 110
MAX_ANCHOR_LINES = 20  # more anchors than this (online re-anchoring) are not drawn
SMALL_MOTION = 0.1  # joints moving less than this fraction of the most-moving one get the zoom panel
LOG_SCALE_RATIO = 4.0  # a deviation panel turns logarithmic when a mark and the data differ more
WIDE = {"lw": 2.4, "alpha": 0.45}  # a measured signal, under its dashed reference
THIN = {"lw": 1.2}


class Mark(NamedTuple):
    """A reference value drawn as a dotted horizontal line, in the unit of its panel."""

    value: float
    label: str
    color: str = "k"


class Curve(NamedTuple):
    """One orientation error curve: a run's "measured" or "theoretical" pose, its label and style."""

    label: str
    run: object
    kind: str
    color: str = "C0"
    ls: str = "-"


def new_figure(title: str, note: str = "", *, mosaic, width=9.0, height=None, **kwargs):
    """A figure of panels laid out by `mosaic` (`Figure.subplot_mosaic`, x shared), a bold title
    and, if given, a note at its foot; returns (figure, {panel name: axes})."""
    height = height or 1.6 + 2.0 * len(mosaic)
    fig = Figure(figsize=(width, height), layout="constrained")
    axes = fig.subplot_mosaic(mosaic, sharex=True, **kwargs)
    fig.suptitle(title, fontsize=10.5, fontweight="bold")
    if note:  # the figure-level x label: the layout keeps room for it below every panel
        fig.supxlabel(note, fontsize=7.5, color="0.35", wrap=True)
    for ax in axes.values():
        ax.grid(alpha=0.3)
    return fig, axes


def legend(fig, handles=None, *, ax=None, **kwargs):
    """The figure's one legend, outside the axes: at the right of `ax` (default: the top-right
    panel), top-aligned with it; every labelled line if no `handles`."""
    if handles is None:
        handles = labelled(fig.axes)
    if ax is None:
        panels = [a for a in fig.axes if a.get_label() != "twin"]
        ax = max(panels, key=lambda a: (a.get_subplotspec().rowspan.start == 0, a.get_subplotspec().colspan.stop))
    kwargs = {"loc": "upper left", "bbox_to_anchor": (1.02, 1.0), "borderaxespad": 0, "fontsize": 8, **kwargs}
    return ax.legend(handles=handles, **kwargs)


def labelled(axes) -> list:
    """The lines of `axes` that have a label for the legend (one per label)."""
    seen = {}
    for ax in axes:
        for line in ax.get_lines():
            if not line.get_label().startswith("_"):
                seen.setdefault(line.get_label(), line)
    return list(seen.values())


def save(fig, path) -> Path:
    """Write `fig` as a PNG at `path` (atomically, `kernel_drake.outputs.write_file`)."""
    write_file(path, lambda p: fig.savefig(p, format="png", dpi=DPI))
    return Path(path)


def has_push(run) -> bool:
    """True when the run was pushed (a nonzero push force in W)."""
    return bool(run.push_W_N.size) and bool(np.any(run.push_W_N))


def push_text(run) -> str:
    """The run's push, e.g. "10 N, 0.5-2.6 s" (peak and span), or "" without one."""
    if not has_push(run):
        return ""
    start, end = push_window(run)
    return f"{np.linalg.norm(run.push_W_N, axis=1).max():.3g} N, {start:.3g}-{end:.3g} s"


def push_window(run) -> tuple[float, float] | None:
    """(start, end) of the run's push (s): the samples at zero either side of it; None without one."""
    if not has_push(run):
        return None
    magnitude = np.linalg.norm(run.push_W_N, axis=1)
    on = np.flatnonzero(magnitude > 1e-9 * magnitude.max())
    return float(run.t_s[max(on[0] - 1, 0)]), float(run.t_s[min(on[-1] + 1, len(run.t_s) - 1)])


def shade_push(axes, run) -> list:
    """The push window as a pale band (gid "push_window") on each of `axes`, if the run was pushed;
    returns its legend entry (none without a push)."""
    window = push_window(run)
    if window is None:
        return []
    for ax in axes:
        ax.axvspan(*window, color="gold", alpha=0.13, lw=0, gid="push_window", label="_push_window")
    return [Patch(color="gold", alpha=0.3, label="push window")]


def goal_line(ax, value: float, label: str, *, color="r"):
    """A goal (a bound the data should stay under) as a dashed line that does not set the axis
    scale: inside the data's range a line, outside it an arrow at the panel's edge with its value
    (gid "goal"); returns the artist."""
    low, high = ax.get_ylim()  # the data's autoscaled range, fixed before the goal is drawn
    if low <= value <= high:
        artist = ax.axhline(value, color=color, ls="--", lw=1, label=label, gid="goal")
        ax.set_ylim(low, high)
        return artist
    up = value > high
    artist = ax.annotate(
        f"{label} {'↑' if up else '↓'}", xy=(0.99, 0.97 if up else 0.03), xycoords="axes fraction",
        ha="right", va="top" if up else "bottom", color=color, fontsize=8, gid="goal",
    )  # fmt: skip
    ax.set_ylim(low, high)
    return artist


def applied_wrench_S(run):
    """The applied push in the sensor frame (torque N·m, force N) if the run was pushed and logged it."""
    wrench = getattr(run, "applied_wrench_S", np.zeros((0, 6)))
    return wrench if has_push(run) and wrench.shape == run.wrench_sensor.shape else None


def draw_anchors(ax, run) -> bool:
    """Dotted vertical lines at the anchors after the first, if at most MAX_ANCHOR_LINES of them."""
    times = run.anchor_times[1:]
    if not times or len(times) > MAX_ANCHOR_LINES:
        return False
    for t in times:
        ax.axvline(t, color="0.55", lw=0.8, ls=":", gid="anchor")
    return True


def anchor_handle(*runs):
    """A legend entry for the anchor lines (a list, empty when `draw_anchors` draws none)."""
    if not any(0 < len(run.anchor_times) - 1 <= MAX_ANCHOR_LINES for run in runs):
        return []
    return [Line2D([], [], color="0.55", lw=0.8, ls=":", label="anchor: a new kernel trajectory")]


def draw_marks(ax, marks):
    """Each `Mark` as a dotted horizontal line across the panel (gid "mark"), labelled."""
    return [ax.axhline(m.value, color=m.color, ls=(0, (1, 1.5)), lw=1.4, label=m.label, gid="mark") for m in marks]


def joint_label(run, j: int) -> str:
    """The label of joint j: `q<j+1>`, with its name when that is not `joint<j+1>`."""
    name = run.joint_names[j]
    return f"q{j + 1}" if name == f"joint{j + 1}" else f"q{j + 1} ({name})"


def small_joints(q_d) -> list[int]:
    """Joints whose desired motion is under SMALL_MOTION of the largest (none if all or none are)."""
    travel = np.ptp(q_d, axis=0) if len(q_d) else np.zeros(0)
    if not travel.size or travel.max() <= 0:
        return []
    small = [j for j, x in enumerate(travel) if x < SMALL_MOTION * travel.max()]
    return small if 0 < len(small) < len(travel) else []


def _joint_names(joints) -> str:
    if len(joints) > 2 and joints == list(range(joints[0], joints[-1] + 1)):
        return f"q{joints[0] + 1}–q{joints[-1] + 1}"
    return ", ".join(f"q{j + 1}" for j in joints)


def _draw_joints(ax, run, joints, *, scale, desired_only):
    for j in joints:
        color = TAB10[j % 10]
        q_d = (run.q_d_rad[:, j] - run.q_d_rad[0, j]) * scale
        if desired_only:
            ax.plot(run.t_s, q_d, color=color, **THIN, label=joint_label(run, j))
            continue
        ax.plot(run.t_s, (run.q_rad[:, j] - run.q_rad[0, j]) * scale, color=color, **WIDE, label=joint_label(run, j))
        ax.plot(run.t_s, q_d, color=color, ls="--", lw=1.0, label="_desired")
    draw_anchors(ax, run)


def _tracking_panel(ax, run, highlight):
    for j in range(run.q_rad.shape[1]):
        width = 2.2 if j in highlight else 1.0
        ax.plot(
            run.t_s, run.tracking_error_rad[:, j] * 1e3, color=TAB10[j % 10], lw=width, label="_track", gid="difference"
        )
    ax.set_ylabel("q − q_d [mrad]")
    ax.set_title("tracking error q − q_d: measured − desired" + _highlight_text(highlight), fontsize=9)
    draw_anchors(ax, run)


def joints_figure(run, *, title, note="", desired_only=False, highlight=()):
    """Joints from the start (rad), a zoom of the small ones (mrad), and q − q_d (mrad) unless
    `desired_only` (see the module docstring)."""
    n = run.q_rad.shape[1]
    small = small_joints(run.q_d_rad)
    top = ["main", "zoom"] if small else ["main"]
    mosaic = [top] if desired_only else [top, ["track", "key"] if small else ["track"]]
    ratios = {"width_ratios": [2.6, 1.0]} if small else {}
    fig, axes = new_figure(title, note, mosaic=mosaic, width=10.0, **ratios)
    _draw_joints(axes["main"], run, range(n), scale=1.0, desired_only=desired_only)
    axes["main"].set_ylabel("q − q(0) [rad]")
    if small:
        _draw_joints(axes["zoom"], run, small, scale=1e3, desired_only=desired_only)
        axes["zoom"].set_title(f"zoom: {_joint_names(small)} [mrad]", fontsize=9)
        axes["zoom"].tick_params(labelbottom=True)
        axes["zoom"].xaxis.set_major_locator(MaxNLocator(nbins=4))  # a narrow panel: few ticks
        axes["zoom"].yaxis.set_major_locator(MaxNLocator(nbins=5))
    if not desired_only:
        _tracking_panel(axes["track"], run, highlight)
    for name, ax in axes.items():
        if name in ("track", "zoom") or (name == "main" and desired_only):
            ax.set_xlabel("time [s]")
    styles = [] if desired_only else [
        Line2D([], [], color="0.3", **WIDE, label="measured q"),
        Line2D([], [], color="0.3", ls="--", lw=1.0, label="desired q_d"),
    ]  # fmt: skip
    joints = [Line2D([], [], color=TAB10[j % 10], lw=2, label=joint_label(run, j)) for j in range(n)]
    window = shade_push([ax for name, ax in axes.items() if name != "key"], run)
    handles = joints + styles + anchor_handle(run) + window
    if "key" in axes:  # the cell beside the tracking panel holds the legend
        axes["key"].axis("off")
        legend(fig, handles, ax=axes["key"], loc="center left", bbox_to_anchor=(0.0, 0.5), ncol=2)
    else:
        legend(fig, handles, ax=axes["zoom" if small else "main"])
    return fig


def _highlight_text(highlight) -> str:
    return f" ({' and '.join(f'q{j + 1}' for j in highlight)} wide)" if highlight else ""


def _log_scale_needed(data_max: float, marks) -> bool:
    values = [abs(m.value) for m in marks if m.value]
    if not values or data_max <= 0:
        return False
    return max(values) > LOG_SCALE_RATIO * data_max or min(values) < data_max / LOG_SCALE_RATIO


def _deviation_panel(ax, run, marks):
    """Measured against theoretical orientation (mrad), marks, |push| on a right axis if pushed."""
    deviation = run.deviation()[0] * 1e3
    top = max([deviation.max(initial=0.0), *(abs(m.value) for m in marks)])
    log = _log_scale_needed(deviation.max(initial=0.0), marks)
    shown = np.maximum(deviation, 1e-3 * top) if log else deviation
    ax.plot(
        run.t_s, shown, color="C3", lw=1.4, label="deviation: angle between measured and theoretical", gid="difference"
    )
    draw_marks(ax, marks)
    if log:
        ax.set_yscale("log")
    ax.set_ylabel("deviation [mrad]" + (" (log)" if log else ""))
    return push_area(ax, run)


def push_area(ax, run) -> list:
    """|push| (N) as a pale area on a right axis behind `ax`'s lines, if the run was pushed;
    returns its legend entries (none without a push)."""
    if not has_push(run):
        return []
    ax_push = ax.twinx()
    ax_push.set_label("twin")
    area = ax_push.fill_between(run.t_s, np.linalg.norm(run.push_W_N, axis=1), color="0.5", alpha=0.18, lw=0)
    area.set_gid("push")
    area.set_label("|push| (right axis) [N]")
    ax_push.set_ylabel("push [N]")
    ax_push.set_ylim(bottom=0)
    ax.set_zorder(ax_push.get_zorder() + 1)  # the lines over the area
    ax.patch.set_visible(False)
    return [area]


def orientation_figure(curves, *, title, note="", deviation_of=None, marks=(), deviation_marks=()):
    """Orientation error angles of `curves` (rad), and the deviation panel of `deviation_of` (mrad)."""
    mosaic = [["error"]] if deviation_of is None else [["error"], ["deviation"]]
    fig, axes = new_figure(title, note, mosaic=mosaic)
    ax = axes["error"]
    dashed = any(c.ls != "-" for c in curves)
    for c in curves:
        style = WIDE if c.ls == "-" and dashed else THIN
        ax.plot(c.run.t_s, c.run.orientation_error_rad[c.kind], color=c.color, ls=c.ls, **style, label=c.label)
        draw_anchors(ax, c.run)
    draw_marks(ax, marks)
    ax.set_ylabel("orientation error [rad]")
    pushed = []
    if deviation_of is not None:
        pushed = _deviation_panel(axes["deviation"], deviation_of, deviation_marks)
        draw_anchors(axes["deviation"], deviation_of)
    list(axes.values())[-1].set_xlabel("time [s]")
    handles = labelled(fig.axes)
    shaded = [ax for name, ax in axes.items() if name != "deviation" or not pushed]  # |push| shows it there
    window = shade_push(shaded, deviation_of if deviation_of is not None else curves[0].run)
    legend(fig, handles + pushed + window + anchor_handle(*(c.run for c in curves)))
    return fig


def position_error_figure(run, *, kind, title, note="", marks=()):
    """The tool point's `kind` position error per world axis (mm), with reference marks."""
    fig, axes = new_figure(title, note, mosaic=[["error"]])
    ax = axes["error"]
    for i, axis in enumerate(AXES):
        ax.plot(run.t_s, run.position_error_m[kind][:, i] * 1e3, color=TAB10[i], **THIN, label=axis)
    draw_marks(ax, marks)
    draw_anchors(ax, run)
    ax.set_ylabel(f"{kind} position error, world frame [mm]")
    ax.set_xlabel("time [s]")
    legend(fig, [*labelled([ax]), *shade_push([ax], run), *anchor_handle(run)])
    return fig


def tool_position_figure(run, *, title, note="", paper_deviation=None):
    """Tool position from the start per world axis (mm), measured and theoretical, one panel each."""
    fig, axes = new_figure(title, note, mosaic=[*([a] for a in AXES), ["difference"]], height=9.5)
    deviation = run.deviation()[1] * 1e3
    for i, axis in enumerate(AXES):
        ax = axes[axis]
        ax.plot(run.t_s, run.position_error_m["measured"][:, i] * 1e3, color="C0", **WIDE, label="measured")
        ax.plot(run.t_s, run.position_error_m["theoretical"][:, i] * 1e3, "--", color="C1", **THIN, label="theoretical")
        draw_anchors(ax, run)
        ax.set_ylabel(f"{axis} − {axis}(0) [mm]")
        text = f"{axis}: max |measured − theoretical| = {np.abs(deviation[:, i]).max(initial=0.0):.2g} mm"
        if paper_deviation and axis in paper_deviation:
            text += f"; the paper's: {paper_deviation[axis]} mm"
        ax.set_title(text, fontsize=9, loc="left")
    _difference_panel(axes["difference"], run)
    window = shade_push(axes.values(), run)
    legend(fig, [*labelled([axes["x"]]), *window, *anchor_handle(run)])
    legend(fig, labelled([axes["difference"]]), ax=axes["difference"])
    return fig


def position_unit(values_m) -> tuple[float, str]:
    """(scale, unit) to show lengths `values_m` (m): µm below a millimetre, else mm."""
    return (1e6, "µm") if np.abs(values_m).max(initial=0.0) < 1e-3 else (1e3, "mm")


def _difference_panel(ax, run):
    """measured − theoretical tool position per world axis, in µm (mm when it reaches a millimetre)."""
    difference = run.deviation()[1]
    scale, unit = position_unit(difference)
    for i, axis in enumerate(AXES):
        ax.plot(run.t_s, difference[:, i] * scale, color=TAB10[i], **THIN, label=f"{axis}: measured − theoretical",
                gid="difference")  # fmt: skip
    draw_anchors(ax, run)
    ax.axhline(0.0, color="0.3", lw=0.6)
    ax.set_ylabel(f"measured − theoretical [{unit}]")
    ax.set_title("the difference, which the curves above hide", fontsize=9, loc="left")
    ax.set_xlabel("time [s]")


def sensor_figure(run, *, title, note=""):
    """The sensor's reading in S (solid) and, if pushed, the applied push in S (dashed)."""
    fig, axes = new_figure(title, note, mosaic=[["force"], ["torque"]])
    applied = applied_wrench_S(run)
    for i, axis in enumerate(AXES):
        for panel, column, name in (("force", 3 + i, "F"), ("torque", i, "M")):
            ax = axes[panel]
            ax.plot(run.t_s, run.wrench_sensor[:, column], color=TAB10[i], **WIDE, label=f"{name}{axis}")
            if applied is not None:
                ax.plot(run.t_s, applied[:, column], color=TAB10[i], ls="--", lw=1.1, label="_applied", gid="applied")
    axes["force"].set_title(
        "sensor frame S, which turns with the wrist"
        + (": a push fixed in the world turns in S" if has_push(run) else ""),
        fontsize=9,
        loc="left",
    )
    axes["force"].set_ylabel("force in S [N]")
    axes["torque"].set_ylabel("torque about S's origin [N·m]")
    axes["torque"].set_xlabel("time [s]")
    for ax in axes.values():
        draw_anchors(ax, run)
    window = shade_push(axes.values(), run)
    handles = [Line2D([], [], color=TAB10[i], lw=2, label=f"{axis}: F{axis}, M{axis}") for i, axis in enumerate(AXES)]
    handles.append(Line2D([], [], color="0.3", **WIDE, label="sensor reading"))
    if applied is not None:
        handles.append(Line2D([], [], color="0.3", ls="--", lw=1.1, label="applied push, expressed in S"))
    legend(fig, handles + window + anchor_handle(run))
    return fig


FILES = ("joints.png", "orientation.png", "tool_position.png", "sensor_wrench.png")


def figures(run, *, title: str | None = None) -> dict:
    """{file name: matplotlib Figure} of the set for `run`; `title` names the run (default run.name)."""
    name = title or run.name
    push = plots.push_text(run)
    pushed = f" (push {push})" if push else " (no push)"
    curves = [
        plots.Curve("measured", run, "measured", "C0", "-"),
        plots.Curve("theoretical (q_d through the model)", run, "theoretical", "C1", "--"),
    ]
    return dict(
        zip(
            FILES,
            (
                plots.joints_figure(run, title=f"{name} — joints: measured and desired{pushed}"),
                plots.orientation_figure(
                    curves, title=f"{name} — tool orientation error, measured and theoretical{pushed}", deviation_of=run
                ),
                plots.tool_position_figure(run, title=f"{name} — tool position, measured and theoretical{pushed}"),
                plots.sensor_figure(run, title=f"{name} — force/torque sensor reading{pushed}"),
            ),
        )
    )


def figure_set(run, out_dir, *, title: str | None = None) -> list[Path]:
    """The set for `run` as PNG files in `out_dir` (created if absent): joints.png,
    orientation.png, tool_position.png, sensor_wrench.png; returns their paths."""
    out = Path(out_dir)
    return [plots.save(fig, out / file) for file, fig in figures(run, title=title).items()]
