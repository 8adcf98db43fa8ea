"""The `kernel-drake drill` command on runs that are not complete drilling runs: one stderr line and the
promised exit code (2 before anything runs or is written, 3 with the outputs written), rounded text and
its progress lines."""

import json

import pytest

from kernel_drake.apps import drill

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
    code = drill.main(["--out", str(out), "--scenarios", str(small), "--set", f"stop.max_deviation_m={limit_m}"])
    captured = capsys.readouterr()
    assert code == 3
    assert captured.err.count("\n") == 1 and "stopped early (outputs written up to then)" in captured.err
    assert str(small) in captured.err and "stop.max_deviation_m" in captured.err
    row = json.loads((out / "drill.json").read_text())["rows"][0]
    assert row["stopped_early"] and row["plunge_mm"] is None and row["breakthrough_s"] is None
    assert (row["max_lateral_mm"] is not None) == fed
    text = (out / "drill.md").read_text()
    assert "Stopped early" in text and "not reached" in text
    assert "[1/1] drill_kernel: " in captured.out and ("before the feed started" in captured.out) != fed
    assert captured.out.rstrip().splitlines()[-1].startswith(f"wrote {out}/: drill.json, drill.md")
    for name in ("drill_forces.png", "drill_deviation.png", "drill_breakthrough.png", "drill_kernel.html"):
        assert (out / name).stat().st_size > 1000, name


def test_numbers_are_rounded_and_durations_read_as_a_person_would():
    assert drill.rounded(0.0031075796080443086, 2) == "0.0031"
    assert drill.rounded(14.83) == "14.8" and drill.rounded(None) == "–" and drill.rounded(-0.01234) == "-0.0123"
    assert drill.duration(14.83) == "15 s" and drill.duration(90.2) == "1 min 30 s"
    assert drill.duration(3.21) == "3.21 s"
