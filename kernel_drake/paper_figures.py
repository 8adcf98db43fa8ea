"""The paper's figures (section 5, Figs. 3-15) that the simulation produces: which plot of which
experiment's run, under the paper's figure number and caption (`write_figures`)."""

from pathlib import Path

from kernel_drake import plots

DIFFERS = (
    "Simulated: reconstructed VS6354B+1 model, start configuration and push (10 N) ours, "
    "q7 rate calibrated on Fig. 5 (1 kernel traj.)."
)


# The paper's figures: (file, plot function, experiment, keyword arguments besides title and note, title).
_PUSHES = {
    "frontal": ("paper_frontal_push", "frontal push", (7, 8, 10)),
    "below": ("paper_push_below", "push from below", (13, 11, 12)),
    "left": ("paper_push_left", "push from the left", (None, 14, 15)),
}


def _push_figures(key: str) -> list[tuple]:
    """Joints (Figs. 7, 13), orientation (8, 11, 14) and sensor (10, 12, 15) of one push experiment."""
    name, what, (joints, orientation, force) = _PUSHES[key]
    figures = (
        []
        if joints is None
        else [
            (
                f"fig{joints:02d}_measured_joints_{key}.png",
                plots.joint_trajectories,
                name,
                {"desired": False},
                f"Paper Fig. {joints} — measured joint kernel trajectories, {what}",
            )
        ]
    )
    figures += [
        (
            f"fig{orientation:02d}_orientation_{key}.png",
            _orientation_of,
            name,
            {},
            f"Paper Fig. {orientation} — measured and theoretical orientation error, {what}"
            + (" (not re-anchored)" if key == "below" else ""),
        ),
        (
            f"fig{force:02d}_force_{key}.png",
            plots.sensor_wrench,
            name,
            {},
            f"Paper Fig. {force} — measured external force (sensor frame), {what}",
        ),
    ]
    return figures


def _orientation_of(path, run, *, title, note):
    curves = [("measured", run, "measured", "-"), ("theoretical", run, "theoretical", "--")]
    return plots.orientation_errors(path, curves, title=title, note=note, deviation_of=run)


def _drift_figures(runs: dict) -> list[tuple]:
    """Figs. 3-6: the kernel trajectories and their theoretical drift, without force."""
    curves = [
        ("1 kernel trajectory", runs["paper_single_kernel"], "theoretical", "-"),
        ("3 kernel trajectories", runs["paper_three_kernels"], "theoretical", "-"),
    ]
    return [
        (
            "fig03_desired_kernel_trajectories_1.png",
            plots.joint_trajectories,
            "paper_single_kernel",
            {"desired": True},
            "Paper Fig. 3 — desired kernel trajectories (1 kernel trajectory)",
        ),
        (
            "fig04_desired_kernel_trajectories_3.png",
            plots.joint_trajectories,
            "paper_three_kernels",
            {"desired": True, "note_extra": " Dotted lines: anchors."},
            "Paper Fig. 4 — desired kernel trajectories (3 kernel trajectories, 1 s)",
        ),
        (
            "fig05_theoretical_orientation_error.png",
            plots.orientation_errors,
            None,
            {"curves": curves},
            "Paper Fig. 5 — theoretical orientation error without force",
        ),
        (
            "fig06_theoretical_position_error.png",
            plots.position_errors,
            "paper_single_kernel",
            {"kind": "theoretical"},
            "Paper Fig. 6 — theoretical position error without force (1 kernel traj.)",
        ),
    ]


def write_figures(runs: dict, out_dir: Path) -> list[Path]:
    """The paper's Figs. 3-15 that the simulation produces, as PNG files in `out_dir`."""
    out_dir = Path(out_dir)
    figures = [*_drift_figures(runs), *_push_figures("frontal"), *_push_figures("below"), *_push_figures("left")]
    figures.insert(
        6,
        (
            "fig09_tool_position_frontal.png",
            plots.tool_position,
            "paper_frontal_push",
            {},
            "Paper Fig. 9 — measured tool position, frontal push",
        ),
    )
    paths = []
    for file, plot, experiment, kwargs, title in sorted(figures):
        kwargs = dict(kwargs)
        note = DIFFERS + kwargs.pop("note_extra", "")
        target = (runs[experiment],) if experiment else (kwargs.pop("curves"),)
        paths.append(plot(out_dir / file, *target, title=title, note=note, **kwargs))
    return paths
