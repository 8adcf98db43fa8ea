"""The figures, as PNG files: the paper's (section 5, Figs. 3-15) drawn from our runs, and those of
the experiments beyond it (the methods compared, online anchors under a long push, a run towards
a singular configuration).

Every paper figure is titled with the paper's figure number and says what differs from the
paper's (the start configuration, the q7 rate's calibration, the push, which the paper does not
give).

Figures are `matplotlib.figure.Figure` objects saved directly (no pyplot): drawing one changes
neither the user's matplotlib backend nor pyplot's list of open figures.
"""

import matplotlib
import numpy as np
from matplotlib.figure import Figure

from kernel_drake.outputs import write_file

TAB10 = matplotlib.colormaps["tab10"].colors
AXES = ("x", "y", "z")
DPI = 110


def _figure(title: str, note: str, rows: int = 1):
    """A paper figure: `rows` panels sharing the time axis, a bold title and a note at the foot."""
    fig = Figure(figsize=(8.0, 2.2 + 2.0 * rows))
    axes = fig.subplots(rows, 1, sharex=True, squeeze=False)
    fig.suptitle(title, fontsize=10.5, fontweight="bold")
    fig.text(0.5, 0.005, note, ha="center", va="bottom", fontsize=7.5, color="0.35", wrap=True)
    return fig, axes[:, 0]


def _write(fig, path):
    write_file(path, lambda p: fig.savefig(p, format="png", dpi=DPI))
    return path


def _save(fig, path):
    """Lay out a `_figure` (room for its note) and write it."""
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    return _write(fig, path)


def _anchors(ax, run):
    for t in run.anchor_times[1:]:
        ax.axvline(t, color="0.6", lw=0.8, ls=":")


def joint_trajectories(path, run, *, title, note, desired: bool):
    """Joint angles relative to the start, q − q0 (rad): desired (q_d) or measured (q)."""
    fig, (ax,) = _figure(title, note)
    q = run.q_d_rad if desired else run.q_rad
    for j, name in enumerate(run.joint_names):
        ax.plot(run.t_s, q[:, j] - q[0, j], color=TAB10[j % 10], label=f"q{j + 1} ({name})")
        if not desired:
            ax.plot(run.t_s, run.q_d_rad[:, j] - run.q_d_rad[0, j], color=TAB10[j % 10], lw=0.8, ls="--")
    _anchors(ax, run)
    ax.set_ylabel("q − q(0)  [rad]")
    ax.set_xlabel("time [s]")
    ax.legend(ncol=4, fontsize=8, loc="best")
    if not desired:
        ax.text(0.01, 0.02, "solid: measured, dashed: desired", transform=ax.transAxes, fontsize=8, color="0.3")
    ax.grid(alpha=0.3)
    return _save(fig, path)


def orientation_errors(path, curves, *, title, note, deviation_of=None):
    """Orientation error angles (rad) over time; `curves` = [(label, run, kind, style)].

    With `deviation_of` (a run), a second panel shows the angle between its measured and its
    theoretical tool orientation (mrad), with the push magnitude for reference.
    """
    fig, axes = _figure(title, note, rows=2 if deviation_of is not None else 1)
    ax = axes[0]
    for label, run, kind, style in curves:
        ax.plot(run.t_s, run.orientation_error_rad[kind], style, label=label)
    ax.set_ylabel("orientation error [rad]")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    if deviation_of is not None:
        run = deviation_of
        ax_d = axes[1]
        ax_d.plot(run.t_s, run.deviation()[0] * 1e3, color="C3", label="measured vs theoretical")
        ax_d.set_ylabel("deviation [mrad]")
        ax_d.grid(alpha=0.3)
        ax_p = ax_d.twinx()
        ax_p.plot(run.t_s, np.linalg.norm(run.push_W_N, axis=1), "k:", lw=1, label="|push| (right axis)")
        ax_p.set_ylabel("push [N]")
        lines = ax_d.get_legend_handles_labels()
        more = ax_p.get_legend_handles_labels()
        ax_d.legend(lines[0] + more[0], lines[1] + more[1], fontsize=8, loc="upper left")
    axes[-1].set_xlabel("time [s]")
    return _save(fig, path)


def position_errors(path, run, *, kind, title, note):
    """Position error of the tool point per world axis (mm)."""
    fig, (ax,) = _figure(title, note)
    for i, axis in enumerate(AXES):
        ax.plot(run.t_s, run.position_error_m[kind][:, i] * 1e3, label=f"{axis}")
    _anchors(ax, run)
    ax.set_ylabel(f"{kind} position error [mm]")
    ax.set_xlabel("time [s]")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return _save(fig, path)


def tool_position(path, run, *, title, note):
    """Measured tool position per world axis (mm, from the start), the theoretical one dashed."""
    fig, axes = _figure(title, note, rows=3)
    for i, (ax, axis) in enumerate(zip(axes, AXES)):
        ax.plot(run.t_s, run.position_error_m["measured"][:, i] * 1e3, label="measured")
        ax.plot(run.t_s, run.position_error_m["theoretical"][:, i] * 1e3, "--", label="theoretical")
        ax.set_ylabel(f"{axis} − {axis}(0) [mm]")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    axes[-1].set_xlabel("time [s]")
    return _save(fig, path)


def sensor_wrench(path, run, *, title, note):
    """The force/torque sensor's reading in the sensor frame: forces (N) and torques (N·m)."""
    fig, (ax_f, ax_t) = _figure(title, note, rows=2)
    for i, axis in enumerate(AXES):
        ax_f.plot(run.t_s, run.wrench_sensor[:, 3 + i], label=f"F{axis}")
        ax_t.plot(run.t_s, run.wrench_sensor[:, i], label=f"M{axis}")
    ax_f.plot(run.t_s, np.linalg.norm(run.push_W_N, axis=1), "k:", lw=1, label="|applied push|")
    ax_f.set_ylabel("force, sensor frame [N]")
    ax_t.set_ylabel("torque, sensor frame [N·m]")
    ax_t.set_xlabel("time [s]")
    for ax in (ax_f, ax_t):
        ax.legend(fontsize=8, ncol=4)
        ax.grid(alpha=0.3)
    return _save(fig, path)


# ---- Beyond the paper ------------------------------------------------------------------------


def methods_orientation(path, push: str, runs: dict, methods):
    """The measured orientation error (rad, log scale) of every method under one push;
    `runs[(method, push)]` is a run (`kernel_drake.methods`)."""
    fig = Figure(figsize=(8.5, 4.5))
    ax = fig.subplots()
    for i, method in enumerate(methods):
        r = runs[(method, push)]
        ax.semilogy(
            r.t_s,
            np.maximum(r.orientation_error_rad["measured"], 1e-7),
            label=method,
            color=TAB10[i % 10],
            ls="-" if i < 10 else "--",
        )
    ax.set_title(f"Measured orientation error, push: {push} (same diagram and servo for every method)", fontsize=10)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("orientation error [rad] (log)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7, ncol=2, loc="lower right")
    fig.tight_layout()
    return _write(fig, path)


def online_stability(path, runs: dict):
    """Tracking error q − q_d (mrad) of the redundant joints q7 (solid) and q5 (dotted) under a
    push from the left; `runs[anchor]` = [(anchor every N samples, run)], one panel per anchor
    source (`kernel_drake.online`)."""
    fig = Figure(figsize=(8.5, 6.5))
    axes = fig.subplots(len(runs), 1, sharex=True, squeeze=False)[:, 0]
    for ax, (anchor, by_samples) in zip(axes, runs.items()):
        for i, (samples, run) in enumerate(by_samples):
            e = run.tracking_error_rad
            ax.plot(run.t_s, e[:, 6] * 1e3, color=f"C{i}", label=f"q7, every {samples} samples")
            ax.plot(run.t_s, e[:, 4] * 1e3, color=f"C{i}", ls=":", lw=0.8)
        ax.set_title(
            f"{anchor} anchors: tracking error q − q_d under a 10 N push from the left (q7 solid, q5 dotted)",
            fontsize=9,
        )
        ax.set_ylabel("q − q_d [mrad]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=3)
    axes[-1].set_xlabel("time [s]")
    fig.tight_layout()
    return _write(fig, path)


def singular_push(path, run, *, name: str, kernel: dict, min_singular_value: float, v_limit_rad_per_s):
    """A run towards a singular configuration: σ_min and dim SF_0 at the anchor, the joints, the
    desired rates of joints 4 and 6 against their limits with torque saturation, and the measured
    orientation error with the push; `kernel` is the run summary's "kernel" block."""
    t, held = run.t_s, kernel["held_from_s"]
    fig = Figure(figsize=(8.5, 9.0))
    axes = fig.subplots(4, 1, sharex=True)
    axes[0].plot(t, run.sigma_min, label="σ_min of [L; A] at the anchor")
    axes[0].axhline(min_singular_value, color="k", ls=":", label="kernel.min_singular_value")
    axes[0].set_ylabel("σ_min")
    ax_dim = axes[0].twinx()
    ax_dim.step(t, run.kernel_dimension, "C3", where="post", lw=0.8)
    ax_dim.set_ylabel("dim SF_0", color="C3")
    for j in range(run.q_rad.shape[1]):
        axes[1].plot(t, run.q_rad[:, j] - run.q_rad[0, j], label=f"q{j + 1}")
    axes[1].set_ylabel("q − q(0) [rad]")
    for j in (3, 5):
        axes[2].plot(t, np.abs(run.v_d_rad_per_s[:, j]) / v_limit_rad_per_s[j], label=f"|q̇{j + 1}_d| / limit")
    axes[2].plot(t, run.saturated.max(axis=1), "k", lw=0.8, label="a torque saturated (1 = yes)")
    axes[2].set_ylabel("fraction of limit")
    axes[3].plot(t, run.orientation_error_rad["measured"], label="measured orientation error [rad]")
    ax_push = axes[3].twinx()
    ax_push.plot(t, np.linalg.norm(run.push_W_N, axis=1), "k:", lw=1)
    ax_push.set_ylabel("push [N]")
    axes[3].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper left")
        if held is not None:
            ax.axvline(held, color="C3", lw=1)
    fig.suptitle(f"{name}: {kernel['status']}" + (f" at t = {held:.3f} s" if held is not None else ""), fontsize=10)
    fig.tight_layout()
    return _write(fig, path)
