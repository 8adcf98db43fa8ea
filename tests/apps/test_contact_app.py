"""`kernel-drake contact` end to end, in a subprocess, on a shortened press: contact.md, contact.json
with its rows, a figure and a recording (with the contact forces, the ghost of the start posture and
the magnified tool path) per scenario; bad input is one line, exit 2, nothing written."""

import json

import matplotlib.image
import pytest

from helpers import DIAGRAMS, recording_blobs, run_script

PRESS = DIAGRAMS / "contact_press.yaml"
ROW_KEYS = {"scenario", "method", "hardware", "ss_error_pct", "overshoot_pct", "settling_s", "contact_losses",
            "tangential_mm", "orientation_mrad", "min_torque_margin", "lunge_mm", "sensor_vs_contact_pct"}  # fmt: skip


def short_press(tmp_path):
    """The press shortened to 0.85 s: contact at ~0.21 s, 20 N (a 0.1 s ramp, a 0.5 s hold)."""
    text = PRESS.read_text().replace("duration_s: 1.8", "duration_s: 0.85")
    text = text.split("  phases:")[0] + "  phases:\n    - {force_N: 20.0, ramp_s: 0.1, hold_s: 0.5}\n"
    path = tmp_path / "short_press.yaml"
    path.write_text(text)
    return path


def test_contact_json_prints_contact_json_and_sends_every_other_line_to_stderr(tmp_path):
    out = tmp_path / "out"
    press = short_press(tmp_path)
    result = run_script("contact", "--out", out, "--scenarios", press, "--set", "duration_s=0.3", "--workers", "1",
                        "--json", timeout=300)  # fmt: skip
    assert result.returncode == 0, result.stderr
    printed = json.loads(result.stdout)  # stdout is the JSON alone
    assert printed == json.loads((out / "contact.json").read_text())
    assert [row["scenario"] for row in printed["rows"]] == ["contact_press"]
    assert "contact: 1/1 scenarios (100 %), 0 failed, 0 remaining" in result.stderr
    assert result.stderr.rstrip().splitlines()[-1] == f"wrote {out}/ (contact.json, contact.md, 1 figure)"


def test_contact_writes_the_table_the_rows_and_a_figure_per_scenario(tmp_path):
    out = tmp_path / "out"
    result = run_script(
        "contact", "--out", out, "--scenarios", short_press(tmp_path), "--record", "--workers", "1", timeout=300
    )
    assert result.returncode == 0, result.stderr
    assert "contact: 1/1 scenarios (100 %), 0 failed, 0 remaining" in result.stdout, result.stdout
    assert (
        result.stdout.rstrip().splitlines()[-1]
        == f"wrote {out}/ (contact.json, contact.md, contact_press.html, 1 figure)"
    )
    rows = json.loads((out / "contact.json").read_text())["rows"]
    assert len(rows) == 1 and set(rows[0]) >= ROW_KEYS, rows
    row = rows[0]
    assert row["scenario"] == "contact_press" and row["hardware"] == "ideal" and row["stopped_early"] is None
    assert row["ss_error_pct"] <= 1.0 and row["contact_losses"] == 0 and row["lunge_mm"] is None
    assert row["sensor_vs_contact_pct"] <= 1.0 and row["orientation_mrad"] <= 2.0
    assert 0 < row["min_torque_margin"] < 1
    text = (out / "contact.md").read_text()
    assert "| contact_press | kernel/linear/explicit | ideal |" in text
    assert f"contact_press (ideal): ss_error_pct = {row['ss_error_pct']:.4g} ≤ 1: met" in text
    blobs = recording_blobs((out / "contact_press.html").read_text())
    assert any(b"contact_forces" in blob for blob in blobs), "Drake's ContactVisualizer draws in the recording"
    assert any(b"plate" in blob for blob in blobs), "the plate is in the scene"
    assert any(b"/drake/ghost/link7/" in blob for blob in blobs), "the ghost of the start posture"
    assert any(b"/drake/path/measured" in blob for blob in blobs), "the magnified tool path"
    assert any(b"/drake/path/commanded" in blob for blob in blobs), "the commanded tool path"
    assert "tool path deviation from the commanded path magnified x100" in (out / "contact_press.html").read_text()
    image = matplotlib.image.imread(out / "contact_press.png")
    assert image.shape[0] > 500 and image.std() > 0.05, "a drawn figure"


@pytest.mark.parametrize("change", [("point_stiffness_N_per_m: 1.0e5", "point_stiffness_N_per_m: -1.0e5")])
def test_bad_contact_scenario_is_one_line_exit_2_nothing_written(tmp_path, change):
    path = tmp_path / "bad.yaml"
    path.write_text(PRESS.read_text().replace(*change))
    out = tmp_path / "out"
    result = run_script("contact", "--out", out, "--scenarios", path)
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "bad.yaml" in lines[0] and "point_stiffness_N_per_m" in lines[0], lines
    assert not out.exists()
