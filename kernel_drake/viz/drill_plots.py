"""The drilling figures (PNG): thrust and torque against depth, tilt and lateral deviation against
depth, the tip's lead over the commanded depth around the breakthrough, the feed's orientation
drift against the re-anchoring period. One line per method, one figure per hardware; the layers shaded."""

import numpy as np
from matplotlib.figure import Figure

from kernel_drake.systems.drilling import CuttingLaw
from kernel_drake.viz.plots import save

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
            ax.axhline(goal, color="r", ls="--", lw=1, label=f"goal ≤ {goal:g}")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
    ax.set_xlabel("tool-point depth below the surface (mm)")
    ax.set_xlim(-0.5, 1e3 * (scenario.drilling.stack_m + scenario.drilling.overtravel_m) + 0.5)
    np.atleast_1d(axes)[0].legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    fig.suptitle(title)
    save(fig, path)


def plot_forces(results, scenario, path, *, hardware="ideal") -> None:
    _depth_panels(results, scenario, path, [("thrust_N", 1.0, "thrust (N)", None),
                                            ("torque_Nm", 1e3, "cutting torque (N·mm)", None)],
                  f"Drilling resistance against depth ({hardware} hardware)")  # fmt: skip


def plot_deviation(results, scenario, path, *, hardware="ideal") -> None:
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
    ax.axhline(2.0, color="r", ls="--", lw=1, label="goal: plunge ≤ 2 mm")
    ax.set_xlim(-3.0, None)
    ax.set_xlabel("time from the breakthrough of the last layer (s)")
    ax.set_ylabel("tip depth − commanded depth (mm)")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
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
