"""The figure set of the paper's Figs. 7-10 for any run (what `kernel-drake run FILE --plots`
writes): its joints with q − q_d, its orientation error (measured, theoretical) and their
deviation, its tool position per axis, its sensor reading with the applied push in the sensor
frame. Titled with the run's name, without the paper's footnote; a run without a push gets no
push curve (`kernel_drake.viz.plots` draws each figure)."""

from __future__ import annotations

from pathlib import Path

from kernel_drake.viz import plots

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
