"""The figures of a study's results table (`kernel_drake.studies.runner.run_study` writes them into
`plots/` at the end), one PNG per metric and view, from the rows whose status is ok or stopped:

* `<metric>__vs__<axis>.png`: the metric against a numeric axis as lines, one line per value of
  a second axis (or per combination of the others, up to `MAX_LINES`); random studies: points;
  a point that stopped early (`stopped`: its metric is up to the stop) is marked ×, not joined to
  the line, and a failed point (no value) is a red triangle on the panel's floor at its x;
* `<metric>__map__<axis_x>__<axis_y>.png`: two numeric axes of a grid (and no third that varies)
  as a heat map, each cell one point (× : stopped early);
* `<metric>__directions.png`: a directions axis (unit vectors) as an equal-area (Mollweide) map of
  the sphere: longitude atan2(y, x), latitude asin(z), each point coloured by the metric; one map
  per value of a second axis (up to `MAX_PANELS`), the largest value where others vary;
* `<metric>__by__<axis>.png`: a metric per value of a categorical axis (bars: median, min-max) in
  a study with no numeric or directions axis, and
  `<metric>__histogram.png` where no axis can carry it (postures).

Figures are `matplotlib.figure.Figure`s (no pyplot, the user's backend untouched), written with
`kernel_drake.viz.plots.save`. Titles, axes and colour bars carry the words of
`kernel_drake.studies.labels` ("max deviation, measured vs theoretical (mrad)", "push peak (N)"),
a metric drawn in the unit its label names. A metric whose positive values spread over more than a factor 100 gets a
logarithmic scale.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.colors import LogNorm
from matplotlib.figure import Figure

from kernel_drake.studies.labels import label, metric_scale, title_text, words_and_unit
from kernel_drake.studies.spec import Study
from kernel_drake.viz.plots import TAB10, save

MAX_LINES = 10
MAX_PANELS = 6
PLOTTED = ("ok", "stopped")


def _file_part(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name).strip("_")


def _numbers(column: pd.Series) -> pd.Series | None:
    """The column as floats if every value is a real number (not a bool), else None."""
    values = column.dropna()
    if values.empty or not all(isinstance(v, (int, float, np.integer, np.floating)) for v in values):
        return None
    if any(isinstance(v, (bool, np.bool_)) for v in values):
        return None
    return column.astype(float)


def _directions(column: pd.Series) -> np.ndarray | None:
    """The column as an (n, 3) array of unit vectors (JSON lists), else None."""
    try:
        vectors = np.array([json.loads(v) for v in column], dtype=float)
    except (TypeError, ValueError):
        return None
    if vectors.ndim != 2 or vectors.shape[1] != 3 or not np.allclose(np.linalg.norm(vectors, axis=1), 1.0, atol=1e-6):
        return None
    return vectors


def _kinds(table: pd.DataFrame, study: Study) -> dict:
    """{axis field: "numeric" | "directions" | "categorical" | "other"}."""
    kinds = {}
    for axis in study.axes:
        column = table[axis.field]
        if axis.directions is not None or _directions(column) is not None:
            kinds[axis.field] = "directions"
        elif _numbers(column) is not None:
            kinds[axis.field] = "numeric"
        elif column.nunique() <= 20 and not column.astype(str).str.startswith("[").any():
            kinds[axis.field] = "categorical"
        else:
            kinds[axis.field] = "other"
    return kinds


def _log_scale(values: pd.Series, ratio: float = 50.0) -> bool:
    """Positive values spread over more than `ratio` (and at least three): a log axis."""
    positive = values[values > 0]
    return len(positive) == len(values) and len(values) > 2 and positive.max() / positive.min() > ratio


def _group_label(others, values) -> str:
    values = values if isinstance(values, tuple) else (values,)
    return ", ".join(f"{words_and_unit(o)[0]} = {v}" for o, v in zip(others, values))


def _failed_marks(ax, failed, x) -> None:
    """Points without a value (failed) as red triangles on the panel's floor, at their x."""
    xs = pd.to_numeric(failed[x], errors="coerce").dropna() if x in failed else pd.Series(dtype=float)
    if not xs.empty:
        ax.plot(xs, np.zeros(len(xs)), ls="none", marker="v", ms=8, color="C3", transform=ax.get_xaxis_transform(),
                clip_on=False, label="failed (no value)", gid="failed")  # fmt: skip


def _lines(table, metric, x, others, *, scatter: bool, failed=None) -> Figure | None:
    fig = Figure(figsize=(7.5, 4.2), layout="constrained")
    ax = fig.add_subplot()
    groups = list(table.groupby(others, sort=True)) if others else [((), table)]
    if len(groups) > MAX_LINES:
        return None
    for i, (values, rows) in enumerate(groups):
        rows = rows.sort_values(x)
        ok, stopped = rows[rows["status"] == "ok"], rows[rows["status"] == "stopped"]
        style = {"ls": "none", "marker": "."} if scatter else {"marker": "o", "ms": 3}
        ax.plot(ok[x].astype(float), ok[metric].astype(float), color=TAB10[i % 10],
                label=_group_label(others, values) or None, gid="ok", **style)  # fmt: skip
        ax.plot(
            stopped[x].astype(float),
            stopped[metric].astype(float),
            ls="none",
            marker="x",
            ms=8,
            color=TAB10[i % 10],
            gid="stopped",
        )  # fmt: skip: a stopped point is not joined to the others
    if (table["status"] == "stopped").any():
        ax.plot([], [], ls="none", marker="x", color="k", label="stopped early (value up to the stop)")
    if _log_scale(table[x].astype(float)):
        ax.set_xscale("log")
    if _log_scale(table[metric].astype(float), ratio=100):
        ax.set_yscale("log")
    if failed is not None:
        _failed_marks(ax, failed, x)
    ax.set(xlabel=label(x), ylabel=label(metric), title=title_text(metric, x))
    ax.grid(alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0)
    return fig


def _heat_map(table, metric, x, y) -> Figure:
    grid = table.pivot_table(index=y, columns=x, values=metric, aggfunc="first").sort_index().sort_index(axis=1)
    fig = Figure(figsize=(7.0, 5.0), layout="constrained")
    ax = fig.add_subplot()
    values = pd.Series(grid.to_numpy(float).ravel()).dropna()
    norm = LogNorm() if _log_scale(values, ratio=100) else None
    image = ax.imshow(grid.to_numpy(float), origin="lower", aspect="auto", cmap="viridis", norm=norm)
    ax.set_xticks(range(grid.shape[1]), [f"{v:.4g}" for v in grid.columns], rotation=45, fontsize=8)
    ax.set_yticks(range(grid.shape[0]), [f"{v:.4g}" for v in grid.index], fontsize=8)
    ax.set(xlabel=label(x), ylabel=label(y), title=label(metric))
    status = table.pivot_table(index=y, columns=x, values="status", aggfunc="first").reindex_like(grid)
    for i, j in zip(*np.nonzero(status.to_numpy() == "stopped")):
        ax.text(j, i, "×", ha="center", va="center", color="w", fontsize=12)
    fig.colorbar(
        image, ax=ax, label=label(metric) + (" (×: stopped early)" if (status == "stopped").any().any() else "")
    )
    return fig


def _directions_map(table, metric, field, others) -> Figure:
    """Mollweide maps (equal-area) of the metric over the directions, one per value of others[0]."""
    panels = list(table.groupby(others[0], sort=True)) if others and table[others[0]].nunique() <= MAX_PANELS else []
    panels = panels or [("", table)]
    values = table[metric].astype(float)
    fig = Figure(figsize=(7.5, 3.6 * len(panels)), layout="constrained")
    for i, (value, rows) in enumerate(panels):
        rows = rows.assign(_d=rows[field].astype(str), _stopped=rows["status"] == "stopped")
        rows = rows.groupby("_d", sort=False).agg({metric: "max", "_stopped": "any"}).reset_index()
        vectors = np.array([json.loads(v) for v in rows["_d"]], dtype=float)
        ax = fig.add_subplot(len(panels), 1, i + 1, projection="mollweide")
        longitude, latitude = np.arctan2(vectors[:, 1], vectors[:, 0]), np.arcsin(np.clip(vectors[:, 2], -1, 1))
        for stopped, marker in ((False, "o"), (True, "X")):
            mine = (rows["_stopped"] == stopped).to_numpy()
            points = ax.scatter(longitude[mine], latitude[mine], c=rows[metric].astype(float)[mine], s=40,
                                marker=marker, cmap="viridis", vmin=values.min(), vmax=values.max())  # fmt: skip
        ax.grid(alpha=0.4)
        ax.tick_params(labelsize=7)
        if value != "":
            ax.set_title(_group_label(others[:1], value), fontsize=9)
        fig.colorbar(points, ax=ax, shrink=0.8, label=label(metric))
    fig.suptitle(f"{words_and_unit(metric)[0]} by {words_and_unit(field)[0]}", fontsize=10)
    fig.supxlabel("equal-area (Mollweide) map: longitude atan2(y, x), latitude asin(z); X: stopped early", fontsize=8)
    return fig


directions_map = (
    _directions_map  # public: the force envelope (kernel_drake.experiments.envelope_report) draws its maps with it
)


def _bars(table, metric, field) -> Figure:
    means = table.groupby(field, sort=True)[metric].agg(["min", "median", "max"])
    fig = Figure(figsize=(7.0, 4.0), layout="constrained")
    ax = fig.add_subplot()
    x = np.arange(len(means))
    ax.bar(x, means["median"], color=TAB10[0], label="median")
    ax.errorbar(x, means["median"], yerr=[means["median"] - means["min"], means["max"] - means["median"]],
                fmt="none", color="k", capsize=4, label="min–max")  # fmt: skip
    ax.set_xticks(x, [str(v) for v in means.index])
    ax.set(
        xlabel=label(field), ylabel=label(metric), title=f"{words_and_unit(metric)[0]} by {words_and_unit(field)[0]}"
    )
    ax.legend(fontsize=8)
    return fig


def _histogram(table, metric) -> Figure:
    values = table[metric].astype(float)
    fig = Figure(figsize=(7.0, 4.0), layout="constrained")
    ax = fig.add_subplot()
    ax.hist(values, bins=max(10, min(50, int(math.sqrt(len(values))) * 2)), color=TAB10[0])
    for q, style in ((5, ":"), (50, "--"), (95, ":")):
        ax.axvline(np.percentile(values, q), color="k", ls=style, lw=1)
    ax.set(xlabel=label(metric), ylabel="points")
    ax.set_title(f"{len(values)} points (dashed: median; dotted: 5th and 95th percentiles)", fontsize=9)
    return fig


def _figures(table, study, metric, kinds, failed=None):
    """(file name, figure or None) of every view of one metric (module docstring)."""
    varying = [f for f in kinds if table[f].astype(str).nunique() > 1]
    numeric = [f for f in varying if kinds[f] == "numeric"]
    out = []
    for x in numeric:
        others = [f for f in varying if f != x]
        lines = _lines(table, metric, x, others, scatter=study.mode == "random", failed=failed)
        out.append((f"{metric}__vs__{x}", lines))
    if study.mode == "grid" and len(numeric) == 2 and len(varying) == 2:
        out.append((f"{metric}__map__{numeric[0]}__{numeric[1]}", _heat_map(table, metric, *numeric)))
    for field in (f for f in varying if kinds[f] == "directions"):
        others = [f for f in varying if f != field]
        out.append((f"{metric}__directions", _directions_map(table, metric, field, others)))
    categorical = [f for f in varying if kinds[f] == "categorical"] if not out else []  # else lines split by them
    out += [(f"{metric}__by__{field}", _bars(table, metric, field)) for field in categorical]
    if not out:
        out.append((f"{metric}__histogram", _histogram(table, metric)))
    return out


def write_plots(table: pd.DataFrame, study: Study, out_dir) -> list[Path]:
    """Every figure of the module docstring for the study's metrics; the paths written."""
    rows = table[table["status"].isin(PLOTTED)]
    failed = table[~table["status"].isin(PLOTTED)]
    if rows.empty:
        return []
    kinds = _kinds(rows, study)
    written = []
    for metric in study.metric_paths():
        numbers = _numbers(rows[metric]) if metric in rows else None
        if numbers is None or numbers.isna().all():
            continue
        usable = rows.assign(**{metric: numbers * metric_scale(metric)}).dropna(subset=[metric])
        for name, fig in _figures(usable, study, metric, kinds, failed):
            if fig is not None:
                written.append(save(fig, Path(out_dir) / f"{_file_part(name)}.png"))
    return written
