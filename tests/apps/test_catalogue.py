"""`kernel-drake list`, `show`, `validate` and `--version`: what is shipped, a scenario fully
resolved, a file checked without running it."""

import subprocess
import sys

import kernel_drake
from kernel_drake.data import DIAGRAMS_DIR, shipped_scenarios
from kernel_drake.sim.scenario import as_dict, load_scenario, loads_scenario
from kernel_drake.studies.points import point_key

from helpers import run_script


def test_list_names_every_shipped_scenario_and_study_with_its_description():
    result = run_script("catalogue")
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    for name in shipped_scenarios():
        assert any(line.split()[:1] == [name] and len(line.split()) > 1 for line in lines), name
    for study in (DIAGRAMS_DIR / "studies").glob("*.yaml"):
        assert any(line.split()[:1] == [study.stem] for line in lines), study.stem
    assert "  vs6354b_7dof.urdf  7 joints" in result.stdout and "kernel.law: force_aware" in result.stdout
    only = run_script("catalogue", "studies")
    assert only.stdout.startswith("studies:") and "scenarios:" not in only.stdout


def test_show_prints_the_resolved_scenario_as_yaml_that_loads_back_to_the_same_scenario(tmp_path):
    result = run_script("show_scenario", "paper_frontal_push", "--set", "pushes[0].peak_N=20")
    assert result.returncode == 0, result.stderr
    shown = loads_scenario(result.stdout)
    direct = load_scenario(DIAGRAMS_DIR / "paper_frontal_push.yaml", overrides=["pushes[0].peak_N=20"])
    assert as_dict(shown) == as_dict(direct)
    assert point_key(shown, "simulate") == point_key(direct, "simulate"), "the same study key: the same run"
    assert "peak_N: 20.0" in result.stdout and "bandwidth_rad_per_s:" in result.stdout, "every field, defaults too"


def test_validate_builds_without_running_and_refuses_a_bad_start_with_one_line(tmp_path):
    ok = run_script("validate_file", "paper_frontal_push")
    assert ok.returncode == 0 and "a valid scenario (7 joints, 3 s, 1 push(es))" in ok.stdout, ok.stderr
    study = run_script("validate_file", "servo_gains")
    assert study.returncode == 0 and "a valid study of 15 points" in study.stdout, study.stderr
    bad = tmp_path / "outside.yaml"
    bad.write_text("arm: {q0_rad: [0.0, 0.35, 0.7, 0.4, -1.2, 0.65, 9.0]}\n")
    refused = run_script("validate_file", bad)
    assert refused.returncode == 2 and refused.stdout == "", refused.stdout
    (line,) = refused.stderr.strip().splitlines()
    assert line.startswith(f"kernel-drake validate: {bad}: arm.q0_rad[6]: ") and "outside the limits" in line, line


def test_version():
    result = subprocess.run([sys.executable, "-m", "kernel_drake", "--version"], capture_output=True, text=True)
    assert result.returncode == 0 and result.stdout.strip() == f"kernel-drake {kernel_drake.__version__}"
