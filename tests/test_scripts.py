"""The examples in scripts/ end to end: each runs in a subprocess, briefly, into a temporary
folder, and what it writes is checked against the physics it shows."""

import json
import subprocess
import sys

import numpy as np

from helpers import KERNEL_TOL, ROOT, SCRIPTS, recording_blobs


def run_example(name: str, *args, cwd) -> str:
    """`python scripts/<name>.py ARGS` in `cwd`; returns its stdout (the exit code must be 0)."""
    command = [sys.executable, str(SCRIPTS / f"{name}.py"), *map(str, args)]
    result = subprocess.run(command, cwd=cwd, capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr[-2000:]
    return result.stdout


def test_simulate_push_plots_the_joints_and_the_orientation_error(tmp_path):
    stdout = run_example("simulate_push", "--duration", "0.4", "--out", tmp_path / "out", cwd=tmp_path)
    png = tmp_path / "out" / "paper_frontal_push.png"
    assert png.stat().st_size > 10_000, "an empty figure"
    deviation_rad = float(stdout.split("max orientation deviation (measured vs theoretical): ")[1].split()[0])
    assert 0 < deviation_rad < 1e-3, f"measured against theoretical orientation: {deviation_rad} rad"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"], "writes only into --out"


def test_draw_diagram_writes_the_block_diagram(tmp_path):
    run_example("draw_diagram", "--out", tmp_path, cwd=ROOT)
    dot = (tmp_path / "paper_frontal_push.dot").read_text()
    assert dot.startswith("digraph")
    for name in ("arm.plant", "kernel_source", "servo", "force_sensor", "pushes", "monitor.theoretical"):
        assert f"name={name}" in dot, f"{name} not in the diagram"


def test_kernel_at_start_is_in_the_kernel_of_the_jacobian(tmp_path):
    run_example("kernel_at_start", "--out", tmp_path, cwd=tmp_path)
    result = json.loads((tmp_path / "paper_frontal_push_kernel.json").read_text())
    A, L, D = np.array(result["A"]), np.array(result["L"]), np.array(result["kernel_directions"]).T
    assert A.shape == L.shape == (3, 7) and D.shape == (7, 1)
    assert abs(D[6, 0] - 1.0) < 1e-12, "joint7, the independent joint, at unit rate"
    assert np.linalg.norm(np.vstack([L, A]) @ D) < KERNEL_TOL, "J k"
    assert result["J_k_norm"] < KERNEL_TOL


def test_record_push_writes_a_standalone_meshcat_recording(tmp_path):
    run_example("record_push", "--duration", "0.3", "--out", tmp_path, cwd=tmp_path)
    html = (tmp_path / "paper_push_left.html").read_text()
    assert "<html" in html.lower() and "meshcat" in html.lower()
    blobs = recording_blobs(html)
    assert blobs and any(b"animation" in blob for blob in blobs), "no recorded animation in the HTML"


def test_reanchoring_more_often_shrinks_the_theoretical_drift(tmp_path):
    run_example("reanchoring_drift", "--set", "duration_s=0.6", "--periods", "0", "0.2", "0.05",
                "--out", tmp_path, cwd=tmp_path)  # fmt: skip
    result = json.loads((tmp_path / "drift.json").read_text())
    assert result["periods_s"] == [0.0, 0.2, 0.05]
    one, every_200ms, every_50ms = result["max_drift_rad"]
    assert one > every_200ms > every_50ms > 0, result
    assert every_50ms < one / 5, "re-anchoring 4x as often should cut the drift by about 4x"
    assert (tmp_path / "drift.png").stat().st_size > 10_000
