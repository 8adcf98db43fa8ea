"""The study figures: labels a person would write (the label table, and the rule for other paths),
metrics drawn in the unit their label names, stopped points as × markers not joined into the line,
failed points as markers on the floor, and no two texts of a figure overlapping."""

import json

import numpy as np
import pandas as pd
import pytest
from matplotlib.image import imread

from kernel_drake.studies import labels, plots
from kernel_drake.studies.spec import Axis, Study

from helpers import overlapping_texts

METRIC = "deviation.orientation_rad.max"


def frontal_table() -> pd.DataFrame:
    """A results table of a 5 × 2 grid: the 80 N projected point stopped early, the 40 N planned one failed."""
    rows = []
    for anchor in ("planned", "projected"):
        for peak in (5.0, 10.0, 20.0, 40.0, 80.0):
            status = "stopped" if (peak, anchor) == (80.0, "projected") else "ok"
            status = "error" if (peak, anchor) == (40.0, "planned") else status
            value = 0.72 if status == "stopped" else np.nan if status == "error" else 1e-5 * peak
            rows.append({"pushes[0].peak_N": peak, "kernel.anchor": anchor, "status": status, METRIC: value})
    return pd.DataFrame(rows)


def study(**kwargs) -> Study:
    axes = [Axis(field="pushes[0].peak_N"), Axis(field="kernel.anchor")]
    return Study(name="frontal", axes=axes, metrics=[METRIC], **kwargs)


def test_labels_a_person_would_write():
    assert labels.label(METRIC) == "max deviation, measured vs theoretical (mrad)"
    assert labels.metric_scale(METRIC) == 1e3
    assert labels.label("pushes[0].peak_N") == "push peak (N)"
    assert labels.label("pushes[0].rise_s") == "push rise (s)", "a path not in the table: from its parts"
    assert labels.label("servo.bandwidth_rad_per_s") == "servo bandwidth (rad/s)"
    assert labels.title_text(METRIC, "pushes[0].peak_N") == "max deviation, measured vs theoretical against push peak"


def test_a_lines_plot_labels_its_axes_and_does_not_join_a_stopped_or_failed_point(tmp_path):
    table = frontal_table()
    paths = plots.write_plots(table, study(), tmp_path)
    assert [p.name for p in paths] == [f"{METRIC}__vs__pushes_0_.peak_N.png"]
    assert imread(paths[0]).std() > 0.05
    rows = table[table["status"].isin(plots.PLOTTED)].assign(**{METRIC: table[METRIC] * 1e3})
    failed = table[table["status"] == "error"]
    fig = plots._lines(rows.dropna(subset=[METRIC]), METRIC, "pushes[0].peak_N", ["kernel.anchor"], scatter=False,
                       failed=failed)  # fmt: skip
    ax = fig.axes[0]
    assert ax.get_xlabel() == "push peak (N)" and ax.get_ylabel() == "max deviation, measured vs theoretical (mrad)"
    assert ax.get_title() == "max deviation, measured vs theoretical against push peak"
    joined = [line for line in ax.get_lines() if line.get_gid() == "ok"]
    assert [line.get_label() for line in joined] == ["re-anchoring source = planned", "re-anchoring source = projected"]
    projected = joined[1]
    assert list(projected.get_xdata()) == [5.0, 10.0, 20.0, 40.0], "the stopped 80 N point is not on the line"
    np.testing.assert_allclose(projected.get_ydata(), [0.05, 0.1, 0.2, 0.4])  # mrad
    (stopped,) = [line for line in ax.get_lines() if line.get_gid() == "stopped" and len(line.get_xdata())]
    assert stopped.get_linestyle() == "None" and stopped.get_marker() == "x"
    assert list(stopped.get_xdata()) == [80.0] and stopped.get_ydata()[0] == pytest.approx(720.0)
    (fail,) = [line for line in ax.get_lines() if line.get_gid() == "failed"]
    assert list(fail.get_xdata()) == [40.0] and fail.get_linestyle() == "None"
    assert not overlapping_texts(fig)


def test_the_other_views_carry_labels_and_no_text_overlaps():
    table = frontal_table()
    table = table[table["status"] != "error"].assign(**{METRIC: lambda t: t[METRIC] * 1e3})
    directions = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]] * 2
    table = table.assign(**{"pushes[0].vector": [json.dumps(d) for d in directions[: len(table)]]})
    grid = table.assign(**{"servo.damping_ratio": [0.5, 0.7, 1.0] * 3})
    figs = {
        "map": plots._heat_map(grid, METRIC, "pushes[0].peak_N", "servo.damping_ratio"),
        "directions": plots._directions_map(table, METRIC, "pushes[0].vector", ["kernel.anchor"]),
        "bars": plots._bars(table, METRIC, "kernel.anchor"),
        "histogram": plots._histogram(table, METRIC),
    }
    assert figs["map"].axes[0].get_xlabel() == "push peak (N)"
    assert figs["map"].axes[0].get_ylabel() == "servo damping ratio"
    assert figs["directions"].get_suptitle() == "max deviation, measured vs theoretical by push direction"
    assert figs["bars"].axes[0].get_xlabel() == "re-anchoring source"
    assert figs["histogram"].axes[0].get_xlabel() == "max deviation, measured vs theoretical (mrad)"
    crowded = {name: pairs for name, fig in figs.items() if (pairs := overlapping_texts(fig))}
    assert not crowded, crowded
