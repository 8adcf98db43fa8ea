"""The paper's figures (section 5, Figs. 3-15) drawn from our runs, as PNG files.

Every figure is titled with the paper's figure number and says what differs from the paper's
(the start configuration, the q7 rate's calibration, the push, which the paper does not give).
"""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from kernel_drake.results import write_atomically  # noqa: E402

JOINT_COLORS = plt.get_cmap("tab10").colors
AXES = ("x", "y", "z")


def _figure(title: str, note: str, rows: int = 1):
    fig, axes = plt.subplots(rows, 1, figsize=(8.0, 2.2 + 2.0 * rows), sharex=True, squeeze=False)
    fig.suptitle(title, fontsize=10.5, fontweight="bold")
    fig.text(0.5, 0.005, note, ha="center", va="bottom", fontsize=7.5, color="0.35", wrap=True)
    return fig, axes[:, 0]


def _save(fig, path):
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    write_atomically(path, lambda p: fig.savefig(p, format="png", dpi=110))
    plt.close(fig)
    return path


def _anchors(ax, run):
    for t in run.anchor_times[1:]:
        ax.axvline(t, color="0.6", lw=0.8, ls=":")


def joint_trajectories(path, run, *, title, note, desired: bool):
    """Joint angles relative to the start, q − q0 (rad): desired (q_d) or measured (q)."""
    fig, (ax,) = _figure(title, note)
    q = run.q_d_rad if desired else run.q_rad
    for j, name in enumerate(run.joint_names):
        ax.plot(run.t_s, q[:, j] - q[0, j], color=JOINT_COLORS[j % 10], label=f"q{j + 1} ({name})")
        if not desired:
            ax.plot(run.t_s, run.q_d_rad[:, j] - run.q_d_rad[0, j], color=JOINT_COLORS[j % 10], lw=0.8, ls="--")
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
