"""The figures of the experiments beyond the paper: the methods compared (`methods_orientation`),
online anchors under a long push (`online_stability`), a run towards a singular configuration
(`singular_push`). Each writes one PNG and returns its path; legends sit outside the axes.

In `methods_orientation` each method *family* (the first word of its name: paper, online,
pseudoinverse, ...) has one colour and each variant in it its own line style and marker, at
offset samples; the families share at most `MAX_LINES_PER_PANEL` lines per panel, and curves
that coincide (within `OVERLAP_TOLERANCE` on at least `OVERLAP_FRACTION` of the samples, on the
log scale of the plot) carry the same "overlap" letter in the legend, explained at the foot.
"""

from __future__ import annotations

import string

import numpy as np
from matplotlib.figure import Figure

from kernel_drake.viz.plots import TAB10, save

FLOOR_RAD = 1e-7  # orientation errors below this are drawn at it (log scale)
MAX_LINES_PER_PANEL = 6
OVERLAP_TOLERANCE = 0.10  # relative: 10 % apart is one line width on a log scale of 6 decades
OVERLAP_FRACTION = 0.5
STYLES = ("-", "--", "-.", ":")
MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*")


def family(method: str) -> str:
    """A method's family: the first word of its name ("online_projected_3ms" -> "online")."""
    return method.split("_")[0]


def method_panels(methods) -> list[list[str]]:
    """The methods in panels of at most MAX_LINES_PER_PANEL lines, families kept together (a
    family larger than a panel gets its own)."""
    families: dict[str, list[str]] = {}
    for method in methods:
        families.setdefault(family(method), []).append(method)
    panels: list[list[str]] = [[]]
    for members in families.values():
        if panels[-1] and len(panels[-1]) + len(members) > MAX_LINES_PER_PANEL:
            panels.append([])
        panels[-1].extend(members)
    return panels


def method_styles(methods) -> dict[str, dict]:
    """Line keyword arguments per method: colour per family, line style and marker per variant."""
    families = list(dict.fromkeys(family(m) for m in methods))
    seen: dict[str, int] = {}
    styles = {}
    for i, method in enumerate(methods):
        k = seen[family(method)] = seen.get(family(method), -1) + 1
        styles[method] = {
            "color": TAB10[families.index(family(method)) % 10],
            "ls": STYLES[k % len(STYLES)],
            "marker": MARKERS[i % len(MARKERS)],
        }
    return styles


def _coincide(a: np.ndarray, b: np.ndarray) -> bool:
    n = min(len(a), len(b))
    if n == 0:
        return False
    close = np.abs(np.log(a[:n]) - np.log(b[:n])) < np.log1p(OVERLAP_TOLERANCE)
    return bool(close.mean() >= OVERLAP_FRACTION)


def overlap_groups(curves: dict) -> dict[str, str]:
    """{method: letter} for the curves (positive arrays by method) that coincide with another;
    coinciding is transitive here (a group joins every curve that coincides with one of it)."""
    names = list(curves)
    group = {name: name for name in names}

    def root(name):
        while group[name] != name:
            name = group[name]
        return name

    for i, a in enumerate(names):
        for b in names[:i]:
            if _coincide(curves[a], curves[b]):
                group[root(a)] = root(b)
    members: dict[str, list[str]] = {}
    for name in names:
        members.setdefault(root(name), []).append(name)
    letters = iter(string.ascii_uppercase)
    return {
        name: letter for group_ in members.values() if len(group_) > 1 for letter in [next(letters)] for name in group_
    }


def _overlap_note(groups: dict[str, str]) -> str:
    by_letter: dict[str, list[str]] = {}
    for name, letter in groups.items():
        by_letter.setdefault(letter, []).append(name)
    parts = [f"overlap {letter}: {', '.join(names)}" for letter, names in sorted(by_letter.items())]
    return (
        f"Curves of one overlap letter lie within {OVERLAP_TOLERANCE:.0%} of each other on at least "
        f"{OVERLAP_FRACTION:.0%} of the samples (markers tell them apart): " + "; ".join(parts) + "."
        if parts
        else ""
    )


def methods_figure(push: str, runs: dict, methods) -> Figure:
    """The measured orientation error (rad, log scale) of every method under one push, families
    in panels; `runs[(method, push)]` is a run (`kernel_drake.experiments.methods`)."""
    curves = {m: np.maximum(runs[(m, push)].orientation_error_rad["measured"], FLOOR_RAD) for m in methods}
    styles, groups, panels = method_styles(methods), overlap_groups(curves), method_panels(methods)
    fig = Figure(figsize=(10.5, 1.4 + 3.0 * len(panels)), layout="constrained")
    axes = fig.subplots(len(panels), 1, sharex=True, sharey=True, squeeze=False)[:, 0]
    for ax, members in zip(axes, panels):
        for method in members:
            t, n = runs[(method, push)].t_s, len(curves[method])
            step = max(n // 10, 1)
            offset = (methods.index(method) * step) // max(len(methods), 1)
            label = method + (f"  [overlap {groups[method]}]" if method in groups else "")
            ax.semilogy(
                t, curves[method], **styles[method], lw=1.4, ms=5, mfc="none", markevery=(offset, step), label=label
            )
        ax.set_title("methods " + ", ".join(dict.fromkeys(family(m) + "_*" for m in members)), fontsize=9, loc="left")
        ax.set_ylabel("orientation error [rad] (log)")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7.5, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(
        f"Measured orientation error, push: {push} (same diagram and servo for every method; "
        f"below {FLOOR_RAD:g} rad drawn at it)",
        fontsize=10,
    )
    note = _overlap_note(groups)
    if note:
        fig.supxlabel(note, fontsize=7.5, color="0.3", wrap=True)  # the layout keeps room for it
    return fig


def methods_orientation(path, push: str, runs: dict, methods):
    """`methods_figure` written as a PNG at `path`."""
    return save(methods_figure(push, runs, list(methods)), path)


def online_stability(path, runs: dict):
    """`online_stability_figure` written as a PNG at `path`."""
    return save(online_stability_figure(runs), path)


def online_stability_figure(runs: dict) -> Figure:
    """Tracking error q − q_d (mrad) of the redundant joints q7 (solid) and q5 (dotted) under a
    push from the left; `runs[anchor]` = [(anchor every N samples, run)], one panel per anchor
    source (`kernel_drake.experiments.online`)."""
    fig = Figure(figsize=(10.0, 6.5), layout="constrained")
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
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0)
    axes[-1].set_xlabel("time [s]")
    return fig


def _singular_axes(fig, run, min_singular_value, v_limit_rad_per_s):
    t = run.t_s
    axes = fig.subplots(4, 1, sharex=True)
    axes[0].plot(t, run.sigma_min, label="σ_min of [L; A] at the anchor")
    axes[0].axhline(min_singular_value, color="k", ls=":", label="kernel.min_singular_value")
    axes[0].set_ylabel("σ_min")
    ax_dim = axes[0].twinx()
    ax_dim.step(t, run.kernel_dimension, "C3", where="post", lw=0.8, label="dim SF_0 (right axis)")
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
    ax_push.plot(t, np.linalg.norm(run.push_W_N, axis=1), "k:", lw=1, label="|push| (right axis) [N]")
    ax_push.set_ylabel("push [N]")
    return axes, (ax_dim, None, None, ax_push)


def singular_push(path, run, **options):
    """`singular_push_figure(run, **options)` written as a PNG at `path`."""
    return save(singular_push_figure(run, **options), path)


def singular_push_figure(run, *, name: str, kernel: dict, min_singular_value: float, v_limit_rad_per_s) -> Figure:
    """A run towards a singular configuration: σ_min and dim SF_0 at the anchor, the joints, the
    desired rates of joints 4 and 6 against their limits with torque saturation, and the measured
    orientation error with the push; `kernel` is the run summary's "kernel" block."""
    held = kernel["held_from_s"]
    fig = Figure(figsize=(10.0, 9.0), layout="constrained")
    axes, twins = _singular_axes(fig, run, min_singular_value, v_limit_rad_per_s)
    axes[3].set_xlabel("time [s]")
    for ax, twin in zip(axes, twins):
        ax.grid(alpha=0.3)
        if held is not None:
            ax.axvline(held, color="C3", lw=1, label="the kernel trajectory holds")
        handles = ax.get_lines() + (twin.get_lines() if twin is not None else [])
        x = 1.01 if twin is None else 1.1  # beyond the right axis of a twin
        ax.legend(handles=handles, fontsize=7, loc="upper left", bbox_to_anchor=(x, 1.0), borderaxespad=0)
    fig.suptitle(f"{name}: {kernel['status']}" + (f" at t = {held:.3f} s" if held is not None else ""), fontsize=10)
    return fig
