"""The `kernel-drake drill` command on runs that are not complete drilling runs: one stderr line and the
promised exit code (2 before anything runs or is written, 3 with the outputs written), rounded text and
its progress lines (the study engine's) and the line naming the outputs."""

import json

import pytest
from distributed import Client

from kernel_drake.apps import contact, drill
from kernel_drake.experiments.drilling import drill_point
from kernel_drake.sim.scenario import load_scenario

import helpers

dask_processes = helpers.dask_processes  # the fixture: a `dask scheduler` and two `dask worker`s

SMALL = """name: drill_kernel
duration_s: 0.4
kernel: {rate_rad_per_s: [0.05], period_s: 0.01}
drilling:
  layers:
    - {thickness_m: 0.001, material: cortical}
    - {thickness_m: 0.001, material: cancellous}
  feed_m_per_s: 0.002
  standoff_m: 0.0002
  overtravel_m: 0.001
  feed_start_s: 0.1
"""


@pytest.fixture
def small(tmp_path):
    path = tmp_path / "drill_small.yaml"
    path.write_text(SMALL)
    return path


@pytest.mark.parametrize(
    ("scenario", "overrides", "says"),
    [
        ("paper_frontal_push", [], "drilling.layers: not a drilling run"),
        (None, ["drilling.layers=[]"], "drilling.layers: not a drilling run"),
        (None, ["duration_s=0.05"], "duration_s: the run ends at 0.05 s, before the feed starts"),
    ],
)
def test_a_scenario_that_is_not_a_drilling_run_is_one_line_and_exit_2_with_nothing_written(
    tmp_path, small, capsys, scenario, overrides, says
):
    out = tmp_path / "out"
    argv = ["--out", str(out), "--scenarios", scenario or str(small)] + [f"--set={o}" for o in overrides]
    assert drill.main(argv) == 2
    captured = capsys.readouterr()
    assert captured.err.count("\n") == 1 and says in captured.err, captured.err
    assert captured.out == "" and not out.exists()


@pytest.mark.parametrize(("limit_m", "fed"), [(1e-6, False), (2e-5, True)], ids=["before_the_feed", "in_the_feed"])
def test_a_run_that_stops_early_writes_its_outputs_and_exits_3(tmp_path, small, capsys, limit_m, fed):
    out = tmp_path / "out"
    argv = ["--out", str(out), "--scenarios", str(small), "--set", f"stop.max_deviation_m={limit_m}", "--workers", "1"]
    code = drill.main(argv)
    captured = capsys.readouterr()
    assert code == 3
    assert captured.err.count("\n") == 1 and "stopped early (outputs written up to then)" in captured.err
    assert str(small) in captured.err and "stop.max_deviation_m" in captured.err
    row = json.loads((out / "drill.json").read_text())["rows"][0]
    assert row["stopped_early"] and row["plunge_mm"] is None and row["breakthrough_s"] is None
    assert (row["max_lateral_mm"] is not None) == fed
    text = (out / "drill.md").read_text()
    assert "Stopped early" in text and "not reached" in text
    assert "drill: 1/1 scenarios (100 %), 0 failed, 0 remaining" in captured.out
    assert (
        captured.out.rstrip().splitlines()[-1] == f"wrote {out}/ (drill.json, drill.md, drill_kernel.html, 4 figures)"
    )
    for name in ("drill_forces.png", "drill_deviation.png", "drill_breakthrough.png", "drill_kernel.html"):
        assert (out / name).stat().st_size > 1000, name


def test_numbers_are_rounded_and_durations_read_as_a_person_would():
    assert drill.rounded(0.0031075796080443086, 2) == "0.0031"
    assert drill.rounded(14.83) == "14.8" and drill.rounded(None) == "–" and drill.rounded(-0.01234) == "-0.0123"
    assert drill.duration(14.83) == "15 s" and drill.duration(90.2) == "1 min 30 s"
    assert drill.duration(3.21) == "3.21 s"


@pytest.mark.slow
def test_drill_on_a_dask_scheduler_with_two_workers_gives_the_serial_rows(tmp_path, small, capsys, dask_processes):
    """Two drilling scenarios submitted to a running `dask scheduler` with two `dask worker`s: the rows
    are the figures of the same runs simulated here, one after another, in the order given; the
    study engine's progress lines and the line naming the outputs are printed."""
    pseudo = tmp_path / "drill_pseudoinverse.yaml"
    pseudo.write_text(SMALL.replace("name: drill_kernel", "name: drill_pseudoinverse").replace(
        "period_s: 0.01}", "method: pseudoinverse}"))  # fmt: skip
    out, paths = tmp_path / "out", [small, pseudo]
    with Client(dask_processes, timeout="30s") as client:
        client.wait_for_workers(2, timeout=60)
    argv = [
        "--out",
        str(out),
        "--scenarios",
        *map(str, paths),
        "--set",
        "duration_s=0.3",
        "--scheduler",
        dask_processes,
    ]
    assert drill.main(argv) == 0
    printed = capsys.readouterr().out
    rows = json.loads((out / "drill.json").read_text())["rows"]
    assert [(r["method"], r["scenario"]) for r in rows] == [("kernel", str(small)), ("pseudoinverse", str(pseudo))]
    for row, path in zip(rows, paths):
        summary, _ = drill_point(load_scenario(path, overrides=["duration_s=0.3"]))
        assert {key: row[key] for key in summary["metrics"]} == summary["metrics"], path.name
    assert f"drill: 2 scenarios on the cluster at {dask_processes} of 2 workers" in printed
    assert "drill: 1/2 scenarios (50 %), 0 failed, 1 remaining, ETA " in printed
    assert "drill: 2/2 scenarios (100 %), 0 failed, 0 remaining, ETA 0 s" in printed
    assert printed.rstrip().splitlines()[-1] == f"wrote {out}/ (drill.json, drill.md, drill_kernel.html, 4 figures)"


@pytest.mark.parametrize("main", [drill.main, contact.main], ids=["drill", "contact"])
def test_workers_and_a_scheduler_together_are_one_line_and_exit_2(tmp_path, capsys, main):
    with pytest.raises(SystemExit) as stop:
        main(["--out", str(tmp_path / "out"), "--workers", "2", "--scheduler", "tcp://127.0.0.1:1"])
    err = capsys.readouterr().err
    assert stop.value.code == 2 and err.count("\n") == 1 and "--workers: a running cluster (--scheduler)" in err
    assert not (tmp_path / "out").exists()


def test_drill_json_prints_drill_json_and_sends_every_other_line_to_stderr(tmp_path, small, capsys):
    out = tmp_path / "out"
    assert drill.main(["--out", str(out), "--scenarios", str(small), "--workers", "1", "--json"]) == 0
    captured = capsys.readouterr()
    printed = json.loads(captured.out)  # stdout is the JSON alone
    assert printed == json.loads((out / "drill.json").read_text())
    assert printed["rows"][0]["method"] == "kernel" and len(printed["drift"]) == 2
    assert "drill: 1/1 scenarios (100 %), 0 failed, 0 remaining" in captured.err
    assert (
        captured.err.rstrip().splitlines()[-1] == f"wrote {out}/ (drill.json, drill.md, drill_kernel.html, 4 figures)"
    )
