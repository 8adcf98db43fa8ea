"""The package's shape: wings that import only downwards (import-linter's contracts in
pyproject.toml), no import dodged inside a function, a docstring on everything public, a public
API named in one place, and a product that says what it is, not how it came to be."""

import ast
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import kernel_drake

from helpers import ROOT

PACKAGE = ROOT / "kernel_drake"
LINT_IMPORTS = Path(sys.executable).parent / "lint-imports"
WINGS = ("kinematics", "robot", "systems", "sim", "viz", "studies", "experiments", "apps")


def modules():
    return sorted(PACKAGE.rglob("*.py"))


def _lint_imports(cwd: Path, pythonpath: Path | None = None) -> subprocess.CompletedProcess:
    env = None if pythonpath is None else {"PYTHONPATH": str(pythonpath), "PATH": "/usr/bin:/bin"}
    return subprocess.run([str(LINT_IMPORTS), "--no-cache"], cwd=cwd, capture_output=True, text=True, timeout=300,
                          env=env)  # fmt: skip


def test_the_import_contracts_hold():
    result = _lint_imports(ROOT)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-2000:]
    assert "Contracts: 2 kept, 0 broken." in result.stdout, result.stdout[-2000:]


def test_the_layers_contract_catches_an_upward_import(tmp_path):
    """A copy of the package in which the paper's math imports the command line breaks the contract."""
    shutil.copytree(PACKAGE, tmp_path / "kernel_drake", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(ROOT / "benchmarks", tmp_path / "benchmarks", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(ROOT / "pyproject.toml", tmp_path / "pyproject.toml")
    pose = tmp_path / "kernel_drake" / "kinematics" / "pose.py"
    pose.write_text(pose.read_text() + "\nfrom kernel_drake.apps import cli  # noqa: E402\n")
    result = _lint_imports(tmp_path, pythonpath=tmp_path)
    assert result.returncode == 1, result.stdout[-2000:] + result.stderr[-2000:]
    assert "kernel_drake.kinematics is not allowed to import kernel_drake.apps" in result.stdout, result.stdout
    assert "kernel_drake.kinematics.pose -> kernel_drake.apps.cli" in result.stdout, result.stdout


def test_every_wing_is_a_layer_of_the_contract():
    text = (ROOT / "pyproject.toml").read_text()
    for wing in WINGS:
        assert f'    "{wing}",' in text, wing
    packages = {p.name for p in PACKAGE.iterdir() if p.is_dir() and (p / "__init__.py").exists()}
    assert packages == set(WINGS), packages


def test_no_import_of_our_own_modules_is_deferred_into_a_function():
    """A deferred import is how a circle hides; the contracts see only top-level imports clearly."""
    deferred = []
    for path in modules():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                for inner in ast.walk(node):
                    if isinstance(inner, ast.ImportFrom) and (inner.module or "").startswith("kernel_drake"):
                        deferred.append(f"{path.relative_to(ROOT)}:{inner.lineno}")
    assert not deferred, deferred


def _layer(module: str, layers: list[str]) -> int:
    """The index of `module`'s wing in the contract's layers (0: the top, apps); the ground's last."""
    wing = module.split(".")[1] if module.count(".") else ""
    return next((i for i, layer in enumerate(layers) if wing in layer.split(" : ")), len(layers) - 1)


def test_a_lazy_import_goes_downwards_like_an_import():
    """`kernel_drake.imports.lazy("kernel_drake.X")` names a module the contracts do not see: it is
    of the caller's wing or one below, and names a module that exists."""
    layers = re.findall(r'^    "([\w :]+)",$', (ROOT / "pyproject.toml").read_text().split("layers = [")[1], re.M)
    found, upward = 0, []
    for path in modules():
        caller = ".".join(path.relative_to(ROOT).with_suffix("").parts)
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Call) and getattr(node.func, "id", None) == "lazy" and node.args:
                target = node.args[0].value
                found += 1
                if target.startswith("kernel_drake"):
                    assert (ROOT / (target.replace(".", "/") + ".py")).is_file(), f"{caller}: {target}"
                    if _layer(target, layers) < _layer(caller, layers):
                        upward.append(f"{caller} -> {target}")
                else:
                    assert target.startswith("pydrake."), f"{caller}: {target}"
    assert found > 20 and not upward, upward


def _public_definitions(path: Path):
    tree = ast.parse(path.read_text())
    yield path.relative_to(ROOT).as_posix(), tree
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)) and not node.name.startswith("_"):
            yield f"{path.relative_to(ROOT).as_posix()}:{node.name}", node
            if isinstance(node, ast.ClassDef):
                for method in node.body:
                    public = isinstance(method, ast.FunctionDef) and not method.name.startswith("_")
                    if public and not any(
                        isinstance(d, ast.Name) and d.id == "property" for d in method.decorator_list
                    ):
                        yield f"{path.relative_to(ROOT).as_posix()}:{node.name}.{method.name}", method


def test_every_module_and_public_function_class_and_method_has_a_docstring():
    """The API pages of the docs are made from these docstrings."""
    missing = [name for path in modules() for name, node in _public_definitions(path) if not ast.get_docstring(node)]
    assert not missing, missing


def test_the_public_api_is_named_in_one_place_and_imports_lazily():
    code = (
        "import sys, kernel_drake\n"
        "assert 'pydrake' not in sys.modules, 'import kernel_drake loaded pydrake'\n"
        "missing = [n for n in kernel_drake.__all__ if getattr(kernel_drake, n, None) is None]\n"
        "assert not missing, missing\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, cwd="/")
    assert result.returncode == 0, result.stderr[-2000:]
    assert {"load_scenario", "build_diagram", "simulate", "Run"} <= set(kernel_drake.__all__)
    with pytest.raises(AttributeError):
        _ = kernel_drake.diagram  # the flat module paths are not kept as aliases


HISTORY = [
    (re.compile(r"\bissues?\b(?! \d+ of Drake)", re.I), "an issue"),
    (re.compile(r"\btoday'?s?\b", re.I), "today"),
    (re.compile(r"\bformer(ly)?\b", re.I), "former"),
    (re.compile(r"before this round", re.I), "a round"),
    (re.compile(r"\b(?=[0-9a-f]*\d)(?=[0-9a-f]*[a-f])[0-9a-f]{7,40}\b"), "a commit hash"),
]
UPSTREAM = re.compile(r"Drake issue \d+|github\.com/\S+|Drake's issue \d+|\(Drake \d+\)")


def test_the_product_does_not_narrate_its_history():
    """Upstream citations (a Drake issue by number, a URL) stay; our own issue numbers, "today's",
    "former" and commit hashes do not belong in the package or the README."""
    found = []
    for path in [*modules(), ROOT / "README.md"]:
        for number, line in enumerate(path.read_text().splitlines(), 1):
            line = UPSTREAM.sub("", line)
            found += [f"{path.relative_to(ROOT)}:{number}: {what}: {line.strip()[:100]}"
                      for pattern, what in HISTORY if pattern.search(line)]  # fmt: skip
    assert not found, "\n".join(found)


def test_every_module_is_on_an_api_page():
    """The API pages (docs/api/, mkdocstrings) show every module's docstrings."""
    pages = "\n".join(p.read_text() for p in (ROOT / "docs" / "api").glob("*.md"))
    shown = set(re.findall(r"^::: (kernel_drake[\w.]*)", pages, re.M))
    wings = [p for p in modules() if p.name != "__init__.py" or p.parent == PACKAGE]  # a wing's page says its concept
    names = {".".join(p.relative_to(ROOT).with_suffix("").parts).removesuffix(".__init__") for p in wings}
    missing = sorted(n for n in names if n not in shown and not n.endswith("__main__"))
    assert not missing, missing


def test_no_tracked_file_holds_a_merge_conflict_marker():
    """A conflict left in a merge (docs included, which neither ruff nor mkdocs reads as code)."""
    tracked = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout.split()
    marker = re.compile(r"^(<{7}|>{7}) ", re.M)
    found = [name for name in tracked if (ROOT / name).suffix in {".py", ".md", ".yaml", ".toml", ".yml", ".cfg", ".ipynb"}
             and (ROOT / name).is_file() and marker.search((ROOT / name).read_text(errors="replace"))]  # fmt: skip
    assert not found, f"merge conflict markers in {found}"
