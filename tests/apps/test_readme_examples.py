"""The README's Python example and the scenario manual's first example work outside the checkout."""

import re
import subprocess
import sys

from helpers import ROOT


def python_blocks(text: str) -> list[str]:
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


def test_the_readme_python_example_runs_from_another_folder(tmp_path):
    (block,) = python_blocks((ROOT / "README.md").read_text())
    result = subprocess.run([sys.executable, "-c", block], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr[-2000:]
    assert "servo" in result.stdout  # the diagram's Graphviz


def test_the_first_scenario_example_of_the_manual_validates_when_copied_out(tmp_path):
    text = (ROOT / "docs" / "scenarios.md").read_text()
    example = re.search(r"```yaml\n(.*?)```", text, flags=re.S).group(1)
    (tmp_path / "my_push.yaml").write_text(example)
    command = [sys.executable, "-m", "kernel_drake", "validate", "my_push.yaml"]
    result = subprocess.run(command, cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
