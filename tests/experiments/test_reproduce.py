"""`kernel-drake reproduce`: every promised file, well-formed; the paper's orderings; the
recordings render an arm in a real (headless) browser."""

import json
import os
import re

import matplotlib.image
import numpy as np
import pytest
from dask.distributed import Client

import kernel_drake
from kernel_drake import load_scenario, simulate
from kernel_drake.apps import plot_run, reproduce_paper
from kernel_drake.experiments import paper

import helpers
from helpers import ROOT, chromium, recording_blobs, run_script, screenshot

dask_processes = helpers.dask_processes  # the fixture: a `dask scheduler` and two `dask worker`s

EXPERIMENTS = paper.EXPERIMENTS
pytestmark = pytest.mark.slow  # one full reproduction (with recordings) shared by the module
FIGURES = (3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15)


@pytest.fixture(scope="module")
def reproduction(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper")
    result = run_script("reproduce_paper", "--out", out, timeout=600)
    assert result.returncode == 0, result.stderr[-3000:]
    return out, result.stdout


def test_progress_and_the_table_are_printed(reproduction):
    _, stdout = reproduction
    assert "reproduce: 5 scenarios on a LocalCluster of " in stdout
    assert "reproduce: 5/5 scenarios (100 %), 0 failed, 0 remaining" in stdout
    for name in EXPERIMENTS:
        assert f"{name}: simulated 3 s in " in stdout
    assert "| experiment | quantity |" in stdout and "calibrated" in stdout
    assert "wrote " in stdout


def test_every_figure_is_a_decodable_png(reproduction):
    out, _ = reproduction
    pngs = sorted((out / "figures").glob("*.png"))
    numbers = sorted(int(re.match(r"fig(\d+)_", p.name).group(1)) for p in pngs)
    assert numbers == list(FIGURES)
    for png in pngs:
        image = matplotlib.image.imread(png)
        assert image.ndim == 3 and image.shape[0] > 300 and image.shape[1] > 500, png.name
        assert image.std() > 0.05, f"{png.name} is blank"


def test_summary_json_has_the_documented_fields(reproduction):
    out, _ = reproduction
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary) >= {"calibration", "comparison", "orderings", "experiments", "files", "wall_time_s"}
    assert summary["kernel_drake_version"] == kernel_drake.__version__
    assert set(summary["experiments"]) == set(EXPERIMENTS)
    for row in summary["comparison"]:
        assert set(row) >= {"experiment", "quantity", "unit", "paper", "ours", "ratio", "kind", "why"}
        assert row["kind"] in ("calibrated", "predicted")
        assert row["ratio"] == pytest.approx(row["ours"] / row["paper"])
        if abs(row["ratio"] - 1) > 0.25:
            assert row["why"], row["quantity"]
    calibrated = [r for r in summary["comparison"] if r["kind"] == "calibrated"]
    assert len(calibrated) == 1 and calibrated[0]["ratio"] == pytest.approx(1.0, abs=1e-3)
    for s in summary["experiments"].values():
        for kind in ("measured", "theoretical"):
            assert s[kind]["orientation_error_rad"]["max"] >= 0
            assert len(s[kind]["position_error_mm"]["max_abs_xyz"]) == 3
    markdown = (out / "summary.md").read_text()
    assert "| paper_push_left |" in markdown and "differs by more than 25 %" in markdown
    # The realistic-hardware band of the shipped cache, on every push experiment's rows.
    pushed = [r for r in summary["comparison"] if r["experiment"] in ("paper_frontal_push", "paper_push_left")]
    for row in pushed:
        assert row["realistic_p05"] <= row["realistic_median"] <= row["realistic_p95"], row
        assert row["paper_inside_band"] == (row["realistic_p05"] <= row["paper"] <= row["realistic_p95"])
    assert paper.REALISTIC_COLUMN in markdown and "## Realistic hardware" in markdown


def test_the_orderings_the_paper_found_hold(reproduction):
    out, _ = reproduction
    summary = json.loads((out / "summary.json").read_text())
    s = summary["experiments"]
    assert (
        s["paper_three_kernels"]["theoretical"]["orientation_error_rad"]["final"]
        < s["paper_single_kernel"]["theoretical"]["orientation_error_rad"]["final"]
    )
    assert (
        s["paper_push_below"]["measured"]["orientation_error_rad"]["max"]
        > s["paper_frontal_push"]["measured"]["orientation_error_rad"]["max"]
    )
    assert all(summary["orderings"].values()), summary["orderings"]


def test_each_recording_is_standalone_with_the_animation(reproduction):
    out, _ = reproduction
    for name in EXPERIMENTS:
        path = out / "recordings" / f"{name}.html"
        assert path.stat().st_size < 20e6
        html = path.read_text()
        assert "<html" in html and "</html>" in html
        assert not re.search(r"<script[^>]+src=\"http", html), "the viewer's JavaScript is inlined"
        commands = recording_blobs(html)
        animations = [c for c in commands if b"set_animation" in c[:40]]
        assert len(animations) == 1, name
        for track in (b"link7", b"push", b"path/measured"):
            assert track in animations[0], (name, track)


def test_reproduce_on_a_dask_scheduler_with_two_workers_logs_the_runs_simulated_here(tmp_path, capsys,
                                                                                     dask_processes):  # fmt: skip
    """The five experiments submitted to a running `dask scheduler` with two `dask worker`s: each
    experiment's logs are those of the same scenario simulated in this process."""
    with Client(dask_processes, timeout="30s") as client:
        client.wait_for_workers(2, timeout=60)
    out = tmp_path / "paper"
    argv = ["--out", str(out), "--duration", "0.4", "--no-record", "--scheduler", dask_processes]
    assert reproduce_paper.main(argv) == 0
    assert f"reproduce: 5 scenarios on the cluster at {dask_processes} of 2 workers" in capsys.readouterr().out
    for name in EXPERIMENTS:
        here = simulate(load_scenario(paper.scenario_path(name), overrides=["duration_s=0.4"])).arrays()
        there = np.load(out / "logs" / f"{name}.npz")
        for key in ("t_s", "q_rad", "q_d_rad", "tau_Nm"):
            np.testing.assert_array_equal(there[key], here[key], err_msg=f"{name}: {key}")


def test_plot_draws_the_paper_figures_again_from_the_saved_logs(reproduction, tmp_path):
    out, _ = reproduction
    folder, drawn = plot_run.plot(out, tmp_path / "plots")
    assert folder == tmp_path / "plots"
    assert sorted(p.name for p in drawn) == sorted(p.name for p in (out / "figures").glob("*.png"))
    for path in drawn:  # the same figures, pixel for pixel, from the logs alone
        np.testing.assert_array_equal(matplotlib.image.imread(path), matplotlib.image.imread(out / "figures" / path.name),
                                      err_msg=path.name)  # fmt: skip


def test_logs_are_saved_per_experiment(reproduction):
    out, _ = reproduction
    for name in EXPERIMENTS:
        logs = np.load(out / "logs" / f"{name}.npz")
        assert logs["q_rad"].shape[1] == 7 and logs["t_s"][-1] == pytest.approx(3.0)


@pytest.mark.skipif(
    chromium() is None and not os.environ.get("CI"),
    reason="no Chromium here (Debian package `chromium`); .ci/run installs it",
)
def test_a_recording_renders_the_arm_in_headless_chromium(reproduction, tmp_path):
    from pydrake.geometry import Meshcat

    assert chromium() is not None, "CI must have Chromium (.ci/run installs it)"
    out, _ = reproduction
    empty = tmp_path / "empty.html"
    meshcat = Meshcat()
    empty.write_text(meshcat.StaticHtml())
    blank = screenshot(empty, tmp_path / "empty.png", tmp_path / "profile_a")
    arm = screenshot(out / "recordings" / "paper_push_below.html", tmp_path / "arm.png", tmp_path / "profile_b")
    changed = np.abs(arm - blank).max(axis=2) > 0.1
    fraction = changed.mean()
    assert fraction > 0.01, f"only {fraction:.2%} of the pixels differ from an empty scene"


def test_record_script_writes_a_standalone_recording_of_any_scenario(tmp_path):
    scenario = tmp_path / "short.yaml"
    scenario.write_text(
        (ROOT / "diagrams" / "arm8_push_left.yaml")
        .read_text()
        .replace("duration_s: 3.0", "duration_s: 0.5")
        .replace("../models/", str(ROOT / "models") + "/")
    )
    out = tmp_path / "recordings"
    result = run_script("record", scenario, "--out", out, timeout=300)
    assert result.returncode == 0, result.stderr[-2000:]
    animations = [c for c in recording_blobs((out / "short.html").read_text()) if b"set_animation" in c[:40]]
    assert len(animations) == 1 and b"link8" in animations[0]


def test_live_meshcat_visualization_of_a_running_diagram():
    from pydrake.geometry import Meshcat

    from kernel_drake.sim.builder import build_diagram, run_built
    from kernel_drake.sim.scenario import load_scenario

    meshcat = Meshcat()
    scenario = load_scenario(ROOT / "diagrams" / "paper_frontal_push.yaml")
    scenario.duration_s = 0.7
    diagram, handles = build_diagram(scenario, meshcat)
    run = run_built(scenario, diagram, handles)
    assert run.stats["stopped_early"] is None
    assert {"visualizer", "push_arrow"} <= set(handles.extra)
    assert meshcat.HasPath("/drake/visualizer") and meshcat.HasPath("push") and meshcat.HasPath("reference_pose")
