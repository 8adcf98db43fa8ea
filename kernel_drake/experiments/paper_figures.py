"""The paper's figures (section 5, Figs. 3-15) that the simulation produces: which panel of which
experiment's run, under the paper's figure number and caption, with the paper's numbers
(`kernel_drake.experiments.paper.PAPER_NUMBERS`) drawn as reference marks where the figure shows their
quantity (`figures`, `write_figures`)."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from kernel_drake.experiments.paper import PAPER_NUMBERS
from kernel_drake.viz import plots

MODEL_NOTE = (
    "Simulated: reconstructed VS6354B+1 model, start configuration{push} ours, "
    "q7 rate calibrated on Fig. 5 (1 kernel traj.)."
)
_QUANTITY = re.compile(r"^(?P<what>.*) \(Fig\. (?P<figure>\d+)(?:, (?P<extra>[^)]*))?\)$")
PAIRED = (4, 6)  # q5 and q7: the pair whose compensation the paper discusses (Figs. 7, 13)


def note(*runs) -> str:
    """The footnote: what is ours, the push only if one of `runs` was pushed."""
    pushes = sorted({plots.push_text(run) for run in runs} - {""})
    return MODEL_NOTE.format(push=f" and push ({'; '.join(pushes)})" if pushes else "")


def paper_numbers(figure: int, experiment: str) -> list:
    """The `PAPER_NUMBERS` of `experiment` that the paper's Fig. `figure` states."""
    found = []
    for number in PAPER_NUMBERS:
        match = _QUANTITY.match(number.quantity)
        if match and int(match["figure"]) == figure and number.experiment == experiment:
            found.append(number)
    return found


def mark_label(number, value: float | None = None, unit: str | None = None) -> str:
    """A mark's legend text, e.g. "paper: theoretical 0.1846 rad at 3 s (1 kernel traj.)"."""
    match = _QUANTITY.match(number.quantity)
    what, extra = match["what"], match["extra"]
    text = f"{value:g}" if value is not None else number.paper_text or f"{number.paper:g}"
    kind = what.split()[0]
    label = f"paper: {kind + ' ' if kind in ('measured', 'theoretical') else ''}{text} {unit or number.unit}"
    label += " at 3 s" if "at 3 s" in what else " max |·|" if "max abs" in what else " max" if "max" in what else ""
    return label + (f" ({extra})" if extra else "")


def _axis(number) -> str:
    return re.search(r"\b([XYZ])\b", number.quantity)[1].lower()


def _position_marks(run, figure: int, experiment: str, kind: str) -> list:
    """Per-axis max |error| marks, drawn on the side of our curve (the paper's text gives magnitudes)."""
    marks = []
    for number in paper_numbers(figure, experiment):
        i = plots.AXES.index(_axis(number))
        ours = run.position_error_m[kind][:, i]
        sign = np.sign(ours[np.argmax(np.abs(ours))]) or 1.0
        label = mark_label(number).replace("max |·|", f"max |{_axis(number)}|")
        marks.append(plots.Mark(sign * number.paper, label, plots.TAB10[i]))
    return marks


def _orientation(runs, figure: int, experiment: str, what: str, title_extra: str = ""):
    run = runs[experiment]
    curves = [
        plots.Curve("measured", run, "measured", "C0", "-"),
        plots.Curve("theoretical", run, "theoretical", "C1", "--"),
    ]
    numbers = paper_numbers(figure, experiment)
    deviation = [n for n in numbers if "deviation" in n.quantity]
    return plots.orientation_figure(
        curves,
        title=f"Paper Fig. {figure} — measured and theoretical orientation error, {what}{title_extra}",
        note=note(run),
        deviation_of=run,
        marks=[plots.Mark(n.paper, mark_label(n), "C0") for n in numbers if n not in deviation],
        deviation_marks=[plots.Mark(n.paper * 1e3, mark_label(n, n.paper * 1e3, "mrad"), "C3") for n in deviation],
    )


def _drift_figures(runs: dict) -> dict:
    """Figs. 3-6: the kernel trajectories and their theoretical drift, without force."""
    single, three = runs["paper_single_kernel"], runs["paper_three_kernels"]
    curves = [
        plots.Curve("1 kernel trajectory", single, "theoretical", "C0"),
        plots.Curve("3 kernel trajectories", three, "theoretical", "C1"),
    ]
    marks = [
        plots.Mark(n.paper, mark_label(n), color)
        for run_name, color in (("paper_single_kernel", "C0"), ("paper_three_kernels", "C1"))
        for n in paper_numbers(5, run_name)
    ]
    title = "Paper Fig. {} — desired kernel trajectories ({})"
    return {
        "fig03_desired_kernel_trajectories_1.png": plots.joints_figure(
            single, title=title.format(3, "1 kernel trajectory"), note=note(single), desired_only=True
        ),
        "fig04_desired_kernel_trajectories_3.png": plots.joints_figure(
            three, title=title.format(4, "3 kernel trajectories, 1 s"), note=note(three), desired_only=True
        ),
        "fig05_theoretical_orientation_error.png": plots.orientation_figure(
            curves,
            title="Paper Fig. 5 — theoretical orientation error without force",
            note=note(single, three),
            marks=marks,
        ),
        "fig06_theoretical_position_error.png": _fig06(single),
    }


def _fig06(single):
    fig = plots.position_error_figure(
        single,
        kind="theoretical",
        title="Paper Fig. 6 — theoretical position error without force (1 kernel traj.)",
        note=note(single),
        marks=_position_marks(single, 6, "paper_single_kernel", "theoretical"),
    )
    fig.axes[0].set_title(
        "the paper's text gives magnitudes: each mark is drawn on our curve's side", fontsize=9, loc="left"
    )
    return fig


def _joints(runs, figure: int, experiment: str, what: str):
    run = runs[experiment]
    title = f"Paper Fig. {figure} — measured joint kernel trajectories, {what}"
    return plots.joints_figure(run, title=title, note=note(run), highlight=PAIRED)


def _sensor(runs, figure: int, experiment: str, what: str):
    run = runs[experiment]
    title = f"Paper Fig. {figure} — measured external force (sensor frame), {what}"
    return plots.sensor_figure(run, title=title, note=note(run))


def _push_figures(runs: dict) -> dict:
    """Figs. 7-15: the three push experiments."""
    frontal = runs["paper_frontal_push"]
    deviation = {_axis(n): n.paper_text for n in paper_numbers(9, "paper_frontal_push")}
    return {
        "fig07_measured_joints_frontal.png": _joints(runs, 7, "paper_frontal_push", "frontal push"),
        "fig08_orientation_frontal.png": _orientation(runs, 8, "paper_frontal_push", "frontal push"),
        "fig09_tool_position_frontal.png": plots.tool_position_figure(
            frontal,
            title="Paper Fig. 9 — measured tool position, frontal push",
            note=note(frontal),
            paper_deviation=deviation,
        ),
        "fig10_force_frontal.png": _sensor(runs, 10, "paper_frontal_push", "frontal push"),
        "fig11_orientation_below.png": _orientation(
            runs, 11, "paper_push_below", "push from below", " (not re-anchored)"
        ),
        "fig12_force_below.png": _sensor(runs, 12, "paper_push_below", "push from below"),
        "fig13_measured_joints_below.png": _joints(runs, 13, "paper_push_below", "push from below"),
        "fig14_orientation_left.png": _orientation(runs, 14, "paper_push_left", "push from the left"),
        "fig15_force_left.png": _sensor(runs, 15, "paper_push_left", "push from the left"),
    }


def figures(runs: dict) -> dict:
    """{file name: matplotlib Figure} of the paper's Figs. 3-15 from the five experiments' runs."""
    return {**_drift_figures(runs), **_push_figures(runs)}


def write_figures(runs: dict, out_dir: Path) -> list[Path]:
    """The paper's Figs. 3-15 that the simulation produces, as PNG files in `out_dir`."""
    out_dir = Path(out_dir)
    return [plots.save(fig, out_dir / file) for file, fig in sorted(figures(runs).items())]
