"""The package as a user installs it: a wheel with the models and scenarios, the `kernel-drake`
command with its subcommands, run from a directory outside the checkout."""

import json
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

from kernel_drake.apps import COMMANDS
from kernel_drake.data import DIAGRAMS_DIR, scenario_file, shipped_scenarios

from helpers import ROOT

pytestmark = pytest.mark.slow  # builds a wheel and a venv (about half a minute)


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """A fresh venv with the wheel installed; the dependencies come from this venv (a .pth
    file), so nothing is downloaded, and the checkout's editable install is not visible there."""
    tmp = tmp_path_factory.mktemp("wheel")
    build = [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(tmp), str(ROOT)]
    subprocess.run(build, check=True, capture_output=True, timeout=300)
    (wheel,) = tmp.glob("kernel_drake-*.whl")
    venv = tmp / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True, timeout=120)
    python = venv / "bin" / "python"
    site = subprocess.run([python, "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"],
                          capture_output=True, text=True, check=True).stdout.strip()  # fmt: skip
    Path(site, "dependencies.pth").write_text(sysconfig.get_path("purelib") + "\n")
    install = [sys.executable, "-m", "pip", "--python", str(python), "install", "--no-deps", "-q", str(wheel)]
    subprocess.run(install, check=True, capture_output=True, timeout=300)
    return wheel, venv, tmp


def test_the_wheel_ships_the_models_and_the_scenarios(installed):
    wheel, _, _ = installed
    names = set(zipfile.ZipFile(wheel).namelist())
    for scenario in shipped_scenarios():
        assert f"kernel_drake/diagrams/{scenario}.yaml" in names, scenario
    assert {"kernel_drake/models/vs6354b_7dof.urdf", "kernel_drake/models/arm8_8dof.urdf"} <= names


def test_the_wheel_holds_every_wing_and_no_benchmark_or_checkout_assumption(installed):
    """benchmarks/ stays in the checkout; nothing installed runs git or looks beside the package."""
    wheel, _, _ = installed
    archive = zipfile.ZipFile(wheel)
    names = set(archive.namelist())
    for wing in ("kinematics", "robot", "systems", "systems/hardware", "sim", "viz", "studies", "experiments", "apps"):
        assert f"kernel_drake/{wing}/__init__.py" in names, wing
    assert not [n for n in names if n.startswith("benchmarks/") or "/benchmark" in n], sorted(names)
    for name in (n for n in names if n.endswith(".py")):
        text = archive.read(name).decode()
        assert "rev-parse" not in text and '"git"' not in text, f"{name} runs git"
        assert "parent.parent" not in text, f"{name} looks outside the package"


def test_a_shipped_scenario_runs_by_name_outside_the_checkout(installed):
    _, venv, tmp = installed
    outside = tmp / "elsewhere"
    outside.mkdir()
    where = subprocess.run([venv / "bin" / "python", "-c", "import kernel_drake; print(kernel_drake.__file__)"],
                           capture_output=True, text=True, cwd=outside, check=True).stdout  # fmt: skip
    assert str(venv) in where and str(ROOT) not in where, where
    for name in ("paper_frontal_push", "arm8_push_left"):  # the second names its model relative to itself
        command = [venv / "bin" / "kernel-drake", "run", name, "--out", f"out_{name}", "--set", "duration_s=0.2"]
        result = subprocess.run(command, capture_output=True, text=True, cwd=outside, timeout=300)
        assert result.returncode == 0, result.stderr
        summary = json.loads((outside / f"out_{name}" / "summary.json").read_text())
        assert summary["duration_s"] == pytest.approx(0.2) and summary["overrides"] == ["duration_s=0.2"]


def test_every_subcommand_has_help(installed):
    _, venv, tmp = installed
    for command in COMMANDS:
        result = subprocess.run([venv / "bin" / "kernel-drake", command, "--help"], capture_output=True, text=True,
                                cwd=tmp, timeout=120)  # fmt: skip
        assert result.returncode == 0 and "usage:" in result.stdout, (command, result.stderr)
    unknown = subprocess.run([venv / "bin" / "kernel-drake", "fly"], capture_output=True, text=True, cwd=tmp)
    assert unknown.returncode == 2 and len(unknown.stderr.strip().splitlines()) == 1


def test_scenario_names_resolve_to_the_shipped_files(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # a folder without scenario files
    assert scenario_file("paper_frontal_push") == DIAGRAMS_DIR / "paper_frontal_push.yaml"
    assert scenario_file("paper_frontal_push.yaml") == DIAGRAMS_DIR / "paper_frontal_push.yaml"
    assert set(shipped_scenarios()) >= {"paper_frontal_push", "arm8_frontal_push", "singular_push"}
