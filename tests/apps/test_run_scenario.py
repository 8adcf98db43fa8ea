"""`kernel-drake run` end to end, in a subprocess: outputs, and bad input."""

import json
import subprocess

import numpy as np
import pytest

import kernel_drake
from kernel_drake.apps.cli import EXIT_BROKEN_PIPE

from helpers import DIAGRAMS, ROOT, app_command
from helpers import run_script as run_named_script


def run_script(*args, cwd=ROOT):
    """`kernel-drake run ARGS` in a subprocess."""
    return run_named_script("run_scenario", *args, cwd=cwd)


def test_writes_logs_summary_and_graphviz(tmp_path):
    scenario = tmp_path / "short.yaml"
    scenario.write_text(
        (DIAGRAMS / "paper_frontal_push.yaml").read_text().replace("duration_s: 3.0", "duration_s: 0.8")
    )
    out = tmp_path / "out"
    result = run_script(scenario, "--out", out, "--graphviz", "--json")
    assert result.returncode == 0, result.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["scenario"] == "paper_frontal_push"
    assert summary["duration_s"] == pytest.approx(0.8)
    assert summary["kernel_drake_version"] == kernel_drake.__version__  # as `kernel-drake --version` says
    for kind in ("measured", "theoretical"):
        block = summary[kind]
        assert block["orientation_error_rad"]["max"] >= block["orientation_error_rad"]["final"] >= 0
        assert len(block["position_error_mm"]["max_abs_xyz"]) == 3
    assert summary["push"]["peak_N"] == pytest.approx(10.0)
    logs = np.load(out / "logs.npz")
    assert logs["q_rad"].shape == (logs["t_s"].size, 7)
    assert "servo" in (out / "diagram.dot").read_text()
    assert json.loads(result.stdout[: result.stdout.rindex("}") + 1])["scenario"] == "paper_frontal_push"


BAD = {
    "unknown_field.yaml": ("duration_s: 1.0\nfoo: 2\n", "foo: unknown field"),
    "unknown_push.yaml": ("pushes: [{direction: sideways}]\n", "pushes[0].direction: unknown 'sideways'"),
    "negative_period.yaml": ("kernel: {period_s: -1.0}\n", "kernel.period_s: must not be negative"),
    "zero_gain.yaml": ("servo: {bandwidth_rad_per_s: 0.0}\n", "servo.bandwidth_rad_per_s: must be positive"),
    "unstable_corrections.yaml": ("servo: {correction_gain: 3.0}\n", "servo.correction_gain: unstable corrections"),
    "malformed.yaml": ("duration_s: [1, 2\n", "not valid YAML"),
    "wrong_type.yaml": ("duration_s: soon\n", "duration_s: expected a float, got 'soon'"),
    "wrong_type_in_section.yaml": ("kernel: {period_s: [1]}\n", "kernel.period_s: expected float, got"),
    "did_you_mean.yaml": ("pushes: [{peak_n: 20}]\n", "pushes[0].peak_n: unknown field (did you mean 'peak_N'?)"),
    "did_you_mean_top.yaml": ("duration: 2\n", "duration: unknown field (did you mean 'duration_s'?)"),
    "duplicate_key.yaml": ("pushes: [{}]\npushes: []\n", "duplicate key 'pushes'"),
    "singular_start.yaml": ("arm: {q0_rad: [0.0, 0.35, 0.7, 0.0, 0.0, 0.0, 0.3]}\n", "arm.q0_rad: singular start"),
    "outside_limits.yaml": ("arm: {q0_rad: [0.0, 0.35, 0.7, 0.4, -1.2, 0.65, 3.0]}\n", "arm.q0_rad[6]"),
    "wrong_joint.yaml": ("kernel: {independent_joints: [joint9]}\n", "kernel.independent_joints: no joint 'joint9'"),
    "missing_model.yaml": ("arm: {model: nowhere.urdf}\n", "arm.model:"),
}


@pytest.mark.parametrize("name", sorted(BAD))
def test_bad_input_is_one_line_exit_2_and_writes_nothing(tmp_path, name):
    text, expected = BAD[name]
    scenario = tmp_path / name
    scenario.write_text(text)
    out = tmp_path / "out"
    result = run_script(scenario, "--out", out)
    assert result.returncode == 2, (result.stdout, result.stderr)
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert str(scenario) in lines[0] and expected in lines[0], lines[0]
    assert "Traceback" not in result.stderr
    assert not out.exists()


def test_missing_file(tmp_path):
    result = run_script(tmp_path / "absent.yaml", "--out", tmp_path / "out")
    assert result.returncode == 2
    assert "absent.yaml: file not found" in result.stderr


def test_a_failed_run_keeps_earlier_outputs_intact(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "summary.json").write_text('{"earlier": true}\n')
    bad = tmp_path / "bad.yaml"
    bad.write_text("pushes: [{direction: nowhere}]\n")
    assert run_script(bad, "--out", out).returncode == 2
    assert json.loads((out / "summary.json").read_text()) == {"earlier": True}
    assert sorted(p.name for p in out.iterdir()) == ["summary.json"]


def test_run_with_plots_and_record_writes_both_from_one_simulation(tmp_path, monkeypatch):
    from kernel_drake.apps import run_scenario

    simulations = []
    real = run_scenario.builder.run_built
    monkeypatch.setattr(run_scenario.builder, "run_built", lambda *a: simulations.append(1) or real(*a))
    out = tmp_path / "out"
    argv = ["paper_push_left", "--out", str(out), "--plots", "--record", "--set", "duration_s=0.6",
            "--set", "pushes[0].start_s=0.1", "--set", "pushes[0].peak_N=20"]  # fmt: skip
    assert run_scenario.main(argv) == 0
    assert len(simulations) == 1, "one simulation for the logs, the figures and the recording"
    assert {p.name for p in (out / "figures").iterdir()} == {"joints.png", "orientation.png", "tool_position.png",
                                                             "sensor_wrench.png"}  # fmt: skip
    assert (out / "recording.html").stat().st_size > 100_000
    summary = json.loads((out / "summary.json").read_text())
    assert summary["overrides"] == argv[-5::2] and summary["push"]["peak_N"] == pytest.approx(20.0)
    assert summary["duration_s"] == pytest.approx(0.6)


def test_a_run_reloads_from_its_directory_with_every_array(tmp_path):
    from kernel_drake.apps import run_scenario
    from kernel_drake.sim.results import Run

    out = tmp_path / "out"
    assert run_scenario.main(["paper_frontal_push", "--out", str(out), "--set", "duration_s=0.3"]) == 0
    run = Run.load(out)
    logs = np.load(out / "logs.npz")
    for key, value in run.arrays().items():
        assert np.array_equal(value, logs[key]), key
    assert run.summary()["kernel"] == json.loads((out / "summary.json").read_text())["kernel"]


def test_the_anchor_count_comes_from_the_source_even_between_log_samples(tmp_path):
    scenario = tmp_path / "often.yaml"
    scenario.write_text("duration_s: 3.0\nlog_period_s: 0.005\nkernel: {period_s: 0.003, anchor: projected}\n")
    result = run_script(scenario, "--out", tmp_path / "out", "--json")
    assert result.returncode == 0, result.stderr
    kernel = json.loads((tmp_path / "out" / "summary.json").read_text())["kernel"]
    assert kernel["anchors"] == 1000 and len(kernel["anchor_times_s"]) == 1000
    assert np.allclose(np.diff(kernel["anchor_times_s"]), 0.003)


def test_overrides_are_checked_like_the_file(tmp_path):
    for override, expected in [("kernel.anchr=projected", "--set kernel.anchr=projected: unknown field (did you mean 'anchor'?)"),
                               ("pushes[0].peak_N=abc", "run: --set pushes[0].peak_N=abc: pushes[0].peak_N: expected a float"),
                               ("kernel.period_s=-1", "run: --set kernel.period_s=-1: kernel.period_s: must not be negative"),
                               ("kernel.anchor", "expected PATH=VALUE")]:  # fmt: skip
        result = run_script("paper_frontal_push", "--out", tmp_path / "out", "--set", override)
        assert result.returncode == 2 and expected in result.stderr, result.stderr
        assert len(result.stderr.strip().splitlines()) == 1 and not (tmp_path / "out").exists()


def test_an_error_of_the_file_names_the_file_whatever_is_set(tmp_path):
    scenario = tmp_path / "bad.yaml"
    scenario.write_text("duration_s: -1.0\n")
    result = run_script(scenario, "--out", tmp_path / "out", "--set", "kernel.period_s=0.5")
    assert result.returncode == 2 and f"{scenario}: duration_s: must be positive" in result.stderr, result.stderr


def test_a_reader_that_closes_the_pipe_early_is_no_traceback(tmp_path):
    """`kernel-drake run … --json | head`: the reader is gone before the summary is printed."""
    command = [*app_command("run_scenario"), "paper_frontal_push", "--out", str(tmp_path / "out"), "--json",
               "--set", "duration_s=0.05"]  # fmt: skip
    with subprocess.Popen(command, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) as process:
        process.stdout.close()  # the reader goes away at once; every write of the run meets a closed pipe
        stderr = process.stderr.read()
        code = process.wait(timeout=120)
    assert code == EXIT_BROKEN_PIPE and stderr == "", stderr
    assert json.loads((tmp_path / "out" / "summary.json").read_text())["duration_s"] == pytest.approx(0.05)


def test_a_misspelt_set_field_names_the_argument_not_the_file(tmp_path):
    result = run_script("paper_frontal_push", "--out", tmp_path / "out", "--set", "pushes[0].peak_n=20")
    assert result.returncode == 2 and not (tmp_path / "out").exists()
    assert result.stderr == "kernel-drake run: --set pushes[0].peak_n=20: unknown field (did you mean 'peak_N'?)\n"
