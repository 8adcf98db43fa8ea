"""What `force-envelope` writes from its rows (`kernel_drake.experiments.envelope.row_record`): envelope.md
and the figures.

* envelope.md: per arm the medians of the static limits at q0, reached by ascent from q0 and at
  the best posture (`kernel_drake.kinematics.capacity`); per arm and method the min / median / max held force (N), the median of held /
  static-at-q0, the median gain over holding still (median over directions of held / held still,
  minus 1); the paper's three directions (static predictions and held force per method); the
  goals measured (holding still within 10 % of the static prediction at q0; the 8-joint arm
  against the 7-joint one per method); why the searches stopped; the run's time and load.
* `held_map_<arm>.png`: the held force over the sphere on equal-area (Mollweide) maps: holding
  still's (N), and each other method's difference from it in the same direction (N, one diverging
  scale centred on 0), so a method that holds more or less than holding still shows;
* `polar_<arm>.png`: the paper's three push planes (horizontal x-y: frontal and left; sagittal
  x-z: frontal and below; frontal y-z: below and left), the static limit at q0, the one ascent
  from q0 reaches and the best along the self-motion manifold drawn for every in-plane direction, and the held force of the
  directions within `PLANE_BAND_DEG` of the plane (their in-plane angle) per method; the radial
  tick labels at the angle farthest from every marker.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
from matplotlib.colors import SymLogNorm
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from kernel_drake.kinematics import capacity
from kernel_drake.outputs import markdown_table
from kernel_drake.studies.store import ran_sentence
from kernel_drake.systems.watchdog import HELD_DEVIATION_M, HELD_DEVIATION_RAD, HELD_SATURATION_S
from kernel_drake.viz.plots import TAB10, save

AGREEMENT = 0.10  # the goal: holding still within 10 % of the static prediction at q0 ...
AGREEMENT_SHARE = 0.90  # ... in 90 % of the directions
PLANE_BAND_DEG = 20.0
MARKERS = ("o", "s", "^", "D", "v", "P")
# (title, in-plane axes e1, e2 of W): the planes of the paper's three pushes
PLANES = (
    ("horizontal x-y (frontal, left)", (1.0, 0.0, 0.0), (0.0, 1.0, 0.0)),
    ("sagittal x-z (frontal, below)", (1.0, 0.0, 0.0), (0.0, 0.0, 1.0)),
    ("frontal y-z (below, left)", (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)),
)


def _frame(rows) -> pd.DataFrame:
    return pd.DataFrame(rows)


def _cell(value, digits=1) -> str:
    return "–" if value is None or (isinstance(value, float) and math.isnan(value)) else f"{value:.{digits}f}"


def gains_over_still(table: pd.DataFrame) -> pd.Series:
    """Per row, held / held still in the same arm and direction, minus 1 (NaN where still held 0)."""
    still = table[table["method"] == "hold_still"].set_index(["arm", "direction_label"])["held_N"]
    base = table.set_index(["arm", "direction_label"]).index.map(still.to_dict())
    return pd.Series(np.where(np.asarray(base, float) > 0, table["held_N"] / np.asarray(base, float) - 1, np.nan),
                     index=table.index)  # fmt: skip


def summary_table(table: pd.DataFrame) -> str:
    """The Markdown table of the held force (N) per arm and method: min, median and max over the directions, the
    median ratio to the static limit at q0 and the median gain over holding still (%)."""
    table = table.assign(gain=gains_over_still(table), ratio=table["held_N"] / table["static_q0_N"])
    lines = []
    for (arm, method), rows in table.groupby(["arm", "method"], sort=False):
        held = rows["held_N"]
        lines.append((arm, method, len(rows), _cell(held.min()), _cell(held.median()), _cell(held.max()),
                      _cell(rows["ratio"].median(), 3), _cell(100 * rows["gain"].median(), 1)))  # fmt: skip
    header = ("arm", "method", "directions", "held min N", "held median N", "held max N",
              "median held / static q0", "median gain over holding still %")  # fmt: skip
    return markdown_table(header, lines)


def static_table(table: pd.DataFrame) -> str:
    """Per arm, the medians over the directions of the static limits: at q0, what ascent from q0
    along the self-motion reaches (the most a margin-climbing law can hold) and the best posture."""
    lines = []
    for arm, rows in table.drop_duplicates(["arm", "direction_label"]).groupby("arm", sort=False):
        q0, climb = rows["static_q0_N"], rows.get("static_climb_N", pd.Series(np.nan, index=rows.index))
        lines.append((arm, len(rows), _cell(q0.median()), _cell(climb.median()), _cell(rows["static_best_N"].median()),
                      _cell((climb / q0).median(), 3), _cell((rows["static_best_N"] / q0).median(), 3),
                      _cell(rows.get("static_climb_offset_rad", climb * np.nan).median(), 2)))  # fmt: skip
    header = ("arm", "directions", "static q0 N (median)", "static climb N (median)", "static best N (median)",
              "median climb / q0", "median best / q0", "median climb offset rad")  # fmt: skip
    return markdown_table(header, lines)


def paper_table(table: pd.DataFrame, methods) -> str:
    """The Markdown table of the paper's three directions: the static limits and each method's held force (N)."""
    paper = table[~table["direction_label"].str.startswith("sphere")]
    lines = []
    for (arm, label), rows in paper.groupby(["arm", "direction_label"], sort=False):
        held = rows.set_index("method")["held_N"]
        first = rows.iloc[0]
        lines.append((arm, label, _cell(first["static_q0_N"]), _cell(first.get("static_climb_N")),
                      _cell(first["static_best_N"]), *(_cell(held.get(m)) for m in methods)))  # fmt: skip
    return markdown_table(("arm", "direction", "static q0 N", "static climb N", "static best N", *methods), lines)


def goals(table: pd.DataFrame) -> list[str]:
    """The goals' numbers, one line each."""
    out = []
    for arm, rows in table[table["method"] == "hold_still"].groupby("arm", sort=False):
        error = (rows["held_N"] / rows["static_q0_N"] - 1).abs()
        share = float((error <= AGREEMENT).mean())
        verdict = "met" if share >= AGREEMENT_SHARE else "not met"
        out.append(f"- {arm}-joint arm, holding still: held within {AGREEMENT:.0%} of the static prediction at q0 "
                   f"in {share:.0%} of {len(rows)} directions (goal ≥ {AGREEMENT_SHARE:.0%}: {verdict}); "
                   f"held / static q0: {spread(rows['held_N'] / rows['static_q0_N'])}, "
                   f"worst |error| {error.max():.1%}")  # fmt: skip
    arms = list(dict.fromkeys(table["arm"]))
    if {"7", "8"} <= set(arms):
        for method, rows in table.groupby("method", sort=False):
            med = rows.groupby("arm")["held_N"].median()
            if {"7", "8"} <= set(med.index):
                out.append(f"- {method}: median held 8-joint {med['8']:.1f} N against 7-joint {med['7']:.1f} N "
                           f"(× {med['8'] / med['7']:.2f})")  # fmt: skip
    return out


def spread(ratios: pd.Series) -> str:
    """'median m (min a, 10 % b, 90 % c, max d)' of a series of ratios, to four decimals."""
    q = ratios.quantile([0.0, 0.1, 0.5, 0.9, 1.0]).to_numpy()
    return f"median {q[2]:.4f} (min {q[0]:.4f}, 10 % {q[1]:.4f}, 90 % {q[3]:.4f}, max {q[4]:.4f})"


def _converged(table: pd.DataFrame, settings: dict) -> str:
    """How many searches ended on a bracket within the resolution, and the widest relative bracket."""
    if "bracket_N" not in table or table.empty:
        return "no searches"
    widths = [(hi - lo) / lo if hi is not None and lo > 0 else math.inf for lo, hi in table["bracket_N"]]
    floor, resolution = settings.get("floor_N", 0.0), settings.get("resolution", 0.0)
    done = sum(w <= resolution or (hi is not None and hi - lo <= floor)
               for w, (lo, hi) in zip(widths, table["bracket_N"]))  # fmt: skip
    finite = [w for w in widths if math.isfinite(w)]
    widest = f"{100 * max(finite):.2f} %" if finite else "–"
    return f"{done} of {len(widths)} searches converged (widest bracket {widest} of its held peak)"


def stop_reasons(table: pd.DataFrame) -> str:
    """The Markdown table of how many directions stopped on each criterion, per arm and method."""
    criterion = table["stop_reason"].str.split(":").str[0]
    counts = table.assign(criterion=criterion).groupby(["arm", "method", "criterion"], sort=False).size()
    return markdown_table(("arm", "method", "why the next step failed", "directions"),
                          [(*key, n) for key, n in counts.items()])  # fmt: skip


def recording_line(recording: dict | None) -> list[str]:
    """The report's Recording section as lines: the recorded trial (push, peak N, outcome), or why there is none;
    empty without a recording."""
    if not recording:
        return []
    if not recording.get("file"):
        return ["## Recording", recording["why"]]
    stop = recording["stopped_early"]
    held = "held to the end" if not stop else f"stopped: {stop['reason']}"
    ratio = recording["ratio_to_static_q0"]
    limit = (f" = {ratio:.2f} × the start posture's static limit ({recording['static_q0_N']:.1f} N)"
             if ratio is not None else " (the start posture's static limit is 0 N)")  # fmt: skip
    return ["## Recording", f"`{recording['file']}`: the force-aware law, arm {recording['arm']}, push "
            f"{recording['direction_label']} {[round(x, 3) for x in recording['direction']]} ramped to "
            f"{recording['peak_N']:.1f} N{limit}; {held}."]  # fmt: skip


def _moving_ramp(settings: dict) -> str:
    ramp = settings.get("moving_ramp_s")
    return "" if ramp is None else f" ({ramp:g} s for the methods whose posture moves with the push)"


def markdown(rows, *, methods, timing: dict, settings: dict, recording: dict | None = None) -> str:
    """The envelope's report in Markdown: the trial settings, the static limits, the held forces, the goals, the stop
    reasons, the recording and the time."""
    table = _frame(rows)
    parts = [
        "# Which pushes can the arm hold? The simulated force envelope",
        f"Held: `stop.criterion: held` (deviation ≤ {HELD_DEVIATION_RAD * 1e3:g} mrad and ≤ {HELD_DEVIATION_M * 1e3:g} mm "
        f"from the theoretical pose, no torque saturation > {HELD_SATURATION_S * 1e3:g} ms, no hold/limit stop of the "
        f"source). Trials: a ramp from {settings['start_s']:g} s at one rate per search, the static limit at q0 over "
        f"{settings['ramp_s']:g} s{_moving_ramp(settings)}, to the peak, held {settings['hold_s']:g} s; a search on "
        f"pushes[0].peak_N bracketed from the static prediction and the failures' forces until the bracket is ≤ "
        f"{100 * settings.get('resolution', 0.0):g} % of the held peak (or {settings.get('floor_N', 0.0):g} N), at most "
        f"{settings['steps']} trials per direction; {_converged(table, settings)}.",
        "## Static limits per arm",
        "Static climb: the local maximum of the static limit that ascent from q0 along the sampled self-motion "
        "manifold reaches (`kernel_drake.kinematics.capacity`): the most a law that climbs the posture's margin can hold, "
        "given time to self-move by the climb offset; static best: the best sample anywhere on the manifold.",
        static_table(table),
        "## Held force per arm and method", summary_table(table),
        "## The paper's three directions", paper_table(table, methods),
        "## Goals", "\n".join(goals(table)),
        "## Why the searches stopped", stop_reasons(table),
        *recording_line(recording),
        "## Time",
        f"{_trials(timing)} in {timing['wall_s']:.0f} s wall on "
        f"{timing['workers']} workers "
        f"({timing['cpus']} CPUs; load average {timing['load_start']} at the start, {timing['load_end']} at the end).",
    ]  # fmt: skip
    return "\n\n".join(parts) + "\n"


def trials_sentence(total: int, ran: int, reused: int, continued: int) -> str:
    """How many of `total` trials ran and how many were on disk (`ran_sentence`), and how many of those
    that ran continued a saved context of their search: "180 trials ran, 120 of them continued from
    a saved context of their search" (nothing about continuing for 0)."""
    words = f", {continued} of them continued from a saved context of their search" if continued else ""
    return ran_sentence(total, ran, reused) + words


def _trials(timing: dict) -> str:
    """The time section's count, `trials_sentence` of `timing` (an envelope.json without `reused`:
    the trials that did not run were on disk)."""
    reused = timing.get("reused", timing["trials"] - timing["ran"])
    return trials_sentence(timing["trials"], timing["ran"], reused, timing.get("continued", 0))


REFERENCE = "hold_still"  # the method the others' held forces are drawn against
METHOD_WORDS = {"hold_still": "holding still", "paper_planned_1s": "paper's planned (1 s)",
                "online_projected": "online projected", "force_aware": "force-aware", "planned": "planned",
                "pseudoinverse": "pseudo-inverse"}  # fmt: skip
MIN_SPAN_N = 0.05  # the difference colour scale spans at least ±this (a map of zeros is not drawn as noise)
# the difference scale is linear within ±this and logarithmic beyond (when it spans more than 10× it), so
# that a few newtons in one direction do not wash out tenths of a newton elsewhere
LINEAR_WITHIN_N = 0.1
MAP_LONGITUDES_DEG = (-120, -60, 0, 60, 120)
MAP_LATITUDES_DEG = (-60, -30, 0, 30, 60)


def method_words(method: str) -> str:
    """A method as the figures name it ("holding still", "force-aware")."""
    return METHOD_WORDS.get(method, method.replace("_", " "))


def held_differences(rows, arm: str) -> tuple[str, pd.DataFrame, dict]:
    """(the reference method, its rows by direction label, {other method: its held force − the
    reference's in the same direction (N), by direction label}) of one arm."""
    table = _frame([r for r in rows if r["arm"] == arm])
    methods = list(dict.fromkeys(table["method"]))
    reference = REFERENCE if REFERENCE in methods else methods[0]
    ref = table[table["method"] == reference].set_index("direction_label")
    diffs = {m: table[table["method"] == m].set_index("direction_label")["held_N"].reindex(ref.index) - ref["held_N"]
             for m in methods if m != reference}  # fmt: skip
    return reference, ref, diffs


def _map_axes(fig, n: int) -> list:
    cols = 1 if n == 1 else 2
    axes = []
    for i in range(n):
        ax = fig.add_subplot(math.ceil(n / cols), cols, i + 1, projection="mollweide")
        ax.set_xticks(np.radians(MAP_LONGITUDES_DEG), [])  # meridians without labels: they would sit on the markers
        ax.set_yticks(np.radians(MAP_LATITUDES_DEG), [f"{d}°" for d in MAP_LATITUDES_DEG])
        ax.tick_params(labelsize=6)
        ax.grid(alpha=0.4)
        axes.append(ax)
    return axes


def held_map(rows, arm: str):
    """One arm's held force on equal-area (Mollweide) maps: the reference method's (holding still's)
    in N, and each other method's difference from it in the same direction (N, a diverging scale
    centred on 0, one scale for all: linear within ±`LINEAR_WITHIN_N`, logarithmic beyond when it
    spans more), titled with the differences' median and range."""
    reference, ref, diffs = held_differences(rows, arm)
    vectors = np.array(list(ref["direction"]), dtype=float)
    lon, lat = np.arctan2(vectors[:, 1], vectors[:, 0]), np.arcsin(np.clip(vectors[:, 2], -1.0, 1.0))
    n = 1 + len(diffs)
    fig = Figure(figsize=(4.6 if n == 1 else 9.6, 0.9 + 2.5 * math.ceil(n / 2)), layout="constrained")
    axes = _map_axes(fig, n)
    points = axes[0].scatter(lon, lat, c=ref["held_N"].to_numpy(float), s=36, cmap="viridis", clip_on=False)
    axes[0].set_title(f"{method_words(reference)}: held force", fontsize=9)
    fig.colorbar(points, ax=axes[0], shrink=0.85, label="held push force (N)")
    values = np.concatenate([d.to_numpy(float) for d in diffs.values()]) if diffs else np.zeros(0)
    span = max(float(np.nanmax(np.abs(values))) if np.isfinite(values).any() else 0.0, MIN_SPAN_N)
    for ax, (method, diff) in zip(axes[1:], diffs.items()):
        d = diff.to_numpy(float)
        norm = SymLogNorm(LINEAR_WITHIN_N, vmin=-span, vmax=span) if span > 10 * LINEAR_WITHIN_N else None
        points = ax.scatter(lon, lat, c=d, s=36, cmap="RdBu", norm=norm, vmin=None if norm else -span,
                            vmax=None if norm else span, edgecolors="0.5", linewidths=0.3, clip_on=False)  # fmt: skip
        ax.set_title(f"{method_words(method)} − {method_words(reference)}: median {np.nanmedian(d):+.3g} N\n"
                     f"(from {np.nanmin(d):+.3g} to {np.nanmax(d):+.3g} N)", fontsize=8)  # fmt: skip
    if diffs:
        bar = fig.colorbar(points, ax=axes[1:], shrink=0.6, label=f"held force − {method_words(reference)}'s (N)")
        if span > 10 * LINEAR_WITHIN_N:  # plain numbers, not powers of ten
            ticks = [v for v in (-100.0, -10.0, -1.0, -0.1, 0.0, 0.1, 1.0, 10.0, 100.0) if abs(v) <= span]
            bar.set_ticks(ticks, labels=[f"{v:+g}" if v else "0" for v in ticks])
    fig.suptitle(f"{arm}-joint arm: the push force held, by the push's direction", fontsize=10)
    fig.supxlabel("equal-area (Mollweide) maps of the push direction: centre +x, edges −x (frontal), right +y, "
                  "left −y (left), top +z (below), bottom −z; meridians every 60°, parallels every 30°\n"
                  f"blue: holds more than {method_words(reference)}, red: less (the scale linear within "
                  f"±{LINEAR_WITHIN_N:g} N, logarithmic beyond)", fontsize=7)  # fmt: skip
    return fig


def quiet_angle_deg(thetas_rad) -> float:
    """The angle (deg, a whole number) farthest from every marker's angle: where a polar plot's radial
    tick labels go so that no marker lies on them; at least 30° from the horizontal (there the
    labels, side by side, would run into each other)."""
    marks = np.degrees(np.asarray(thetas_rad, float)) % 360.0
    candidates = np.array([a for a in range(360) if abs(math.sin(math.radians(a))) >= 0.5], dtype=float)
    if marks.size == 0:
        return 60.0
    gap = np.abs((candidates[:, None] - marks[None, :] + 180.0) % 360.0 - 180.0).min(axis=1)
    return float(candidates[int(np.argmax(gap))])


def _in_plane(vectors, e1, e2):
    v = np.asarray(vectors, float)
    normal = np.cross(e1, e2)
    near = np.abs(v @ normal) <= math.sin(math.radians(PLANE_BAND_DEG))
    return near, np.arctan2(v @ np.asarray(e2), v @ np.asarray(e1))


def polar_slices(rows, case, methods, samples: int = 180):
    """The three planes of the paper's pushes: static limits (q0, best) and held forces (N)."""
    fig = Figure(figsize=(13.0, 4.8), layout="constrained")
    table = _frame([r for r in rows if r["arm"] == case.name])
    angles = np.linspace(-math.pi, math.pi, samples + 1)
    for i, (title, e1, e2) in enumerate(PLANES):
        ax = fig.add_subplot(1, 3, i + 1, projection="polar")
        circle = np.outer(np.cos(angles), e1) + np.outer(np.sin(angles), e2)
        dense = capacity.best_postures(case.arm, case.motion, circle, case.point_m)
        ax.plot(angles, dense.at_q0_N, color="black", lw=1.5, label="static limit at q0")
        ax.plot(angles, dense.best_N, color="black", lw=1.0, ls="--", label="static limit, best posture")
        ax.plot(angles, dense.climb_N, color="0.45", lw=1.0, ls=":", label="static limit, ascent from q0")
        marked = []
        for k, method in enumerate(methods):
            mine = table[table["method"] == method]
            near, theta = _in_plane(list(mine["direction"]), e1, e2) if len(mine) else ([], [])
            if len(mine) and np.any(near):
                theta = np.asarray(theta)[near]
                marked.extend(theta)
                if k == 0:  # each direction's own static limit at q0 (it is off the plane by up to the band)
                    ax.scatter(theta, mine["static_q0_N"].to_numpy()[near], s=70, facecolors="none",
                               edgecolors="black", linewidths=0.8, label="its static limit at q0", zorder=2)  # fmt: skip
                ax.scatter(theta, mine["held_N"].to_numpy()[near], s=34 - 6 * k, color=TAB10[k % 10],
                           marker=MARKERS[k % len(MARKERS)], label=f"held: {method}", zorder=3)  # fmt: skip
        ax.set_title(
            f"{title}\nangle from +{'xyz'[int(np.argmax(e1))]} towards +{'xyz'[int(np.argmax(e2))]}", fontsize=9
        )
        ax.tick_params(labelsize=7)
        ax.set_rlabel_position(quiet_angle_deg(marked))  # the radial tick labels clear of the markers
        ax.yaxis.set_major_locator(MaxNLocator(nbins=4))
    handles, labels = fig.axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=4, fontsize=8)
    fig.suptitle(f"{case.name}-joint arm: push limits (N) in the paper's push planes; held: directions within "
                 f"{PLANE_BAND_DEG:g}° of the plane", fontsize=10)  # fmt: skip
    return fig


def write_figures(rows, cases, methods, directory) -> list:
    """Write the held-force map and the polar slices of each arm case into `directory`; returns the paths."""
    paths = []
    for case in cases:
        paths.append(save(held_map(rows, case.name), directory / f"held_map_{case.name}.png"))
        paths.append(save(polar_slices(rows, case, methods), directory / f"polar_{case.name}.png"))
    return paths
