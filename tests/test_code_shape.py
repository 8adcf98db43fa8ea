"""The code stays small and side-effect free: short functions (a module is as long as its concept
needs), short examples, and importing the package changes nothing about the user's matplotlib or
logging."""

import ast
import inspect
import subprocess
import sys

from helpers import ROOT, SCRIPTS

MAX_FUNCTION_LINES = 60
MAX_EXAMPLE_LINES = 80  # scripts/: examples of the Python API
PACKAGE = ROOT / "kernel_drake"


def function_lengths(path):
    """(name, lines) of every function in a file; a function that defines a class (a
    `TemplateSystem` factory) counts by the methods of that class, not as a whole."""
    found = []

    def visit(node, prefix):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)):
                factory = any(isinstance(inner, ast.ClassDef) for inner in child.body)
                if not factory:
                    found.append(
                        (f"{path.name}:{child.lineno}:{prefix}{child.name}", child.end_lineno - child.lineno + 1)
                    )
                visit(child, f"{prefix}{child.name}.")
            elif isinstance(child, ast.ClassDef):
                visit(child, f"{prefix}{child.name}.")

    visit(ast.parse(path.read_text()), "")
    return found


def test_no_function_in_the_package_is_longer_than_60_lines():
    long = [
        (name, n)
        for path in sorted(PACKAGE.rglob("*.py"))
        for name, n in function_lengths(path)
        if n > MAX_FUNCTION_LINES
    ]
    assert not long, f"functions over {MAX_FUNCTION_LINES} lines: {long}"


def test_the_examples_stay_short():
    examples = {p.name: len(p.read_text().splitlines()) for p in SCRIPTS.glob("*.py")}
    assert len(examples) >= 4, sorted(examples)
    assert max(examples.values()) < MAX_EXAMPLE_LINES, {k: v for k, v in examples.items() if v >= MAX_EXAMPLE_LINES}


def test_every_example_has_a_docstring_main_and_a_keyword_only_run():
    """As Drake's examples: a module docstring (argparse's description), `main()` and
    `run(*, scenario, ...)`; imports from the specific modules, not `pydrake.all`."""
    for path in sorted(SCRIPTS.glob("*.py")):
        tree = ast.parse(path.read_text())
        assert ast.get_docstring(tree), f"{path.name}: no module docstring"
        functions = {node.name: node for node in tree.body if isinstance(node, ast.FunctionDef)}
        assert "main" in functions, f"{path.name}: no main()"
        run = functions.get("run")
        assert run and "scenario" in [a.arg for a in run.args.kwonlyargs], f"{path.name}: no run(*, scenario, ...)"
        assert not run.args.args, f"{path.name}: run takes keyword arguments only"
        assert "description=__doc__" in path.read_text(), f"{path.name}: argparse without description=__doc__"
        imported = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
        assert "pydrake.all" not in imported, f"{path.name}: imports pydrake.all"


def test_importing_the_package_has_no_side_effects():
    modules = sorted(".".join(p.relative_to(PACKAGE).with_suffix("").parts) for p in PACKAGE.rglob("*.py"))
    modules = [m.removesuffix(".__init__") for m in modules if m != "__init__"]
    code = "\n".join(
        [
            "import logging, sys, matplotlib",
            "def backend(): return dict.__getitem__(matplotlib.rcParams, 'backend')",  # raw: no auto-resolution
            "before = (list(logging.getLogger('drake').filters), list(logging.root.handlers), backend())",
            *[f"import kernel_drake.{m}" for m in modules],
            "after = (list(logging.getLogger('drake').filters), list(logging.root.handlers), backend())",
            "assert before == after, ('importing kernel_drake changed logging or the matplotlib backend', before, after)",
            "assert 'matplotlib.pyplot' not in sys.modules, 'pyplot imported (it picks a backend)'",
        ]
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, cwd="/")
    assert result.returncode == 0, result.stderr[-2000:]
    assert len(modules) >= 20, modules


def test_the_readme_states_the_bounds_the_code_enforces():
    """The README's "Bad input" paragraph says every bound; this keeps its numbers the code's."""
    from kernel_drake import config, readback
    from kernel_drake.robot import model_file
    from kernel_drake.sim import scenario
    from kernel_drake.studies import runner, spec
    from kernel_drake.systems import watchdog
    from kernel_drake.systems.hardware import config as hardware

    readme = (ROOT / "README.md").read_text()
    stated = [
        f"at most {config.MAX_FILE_BYTES / 1e6:g} MB",
        f"a model file at most {model_file.MAX_MODEL_BYTES / 1e6:g} MB",
        f"a mesh {model_file.MAX_MESH_BYTES / 1e6:g} MB",
        f"at most {config.MAX_DEPTH} deep",
        f"{config.MAX_NODES:,} values",
        f"at most {config.MAX_LIST} values",
        f"at most {scenario.MAX_PUSHES} pushes",
        f"{scenario.MAX_SAMPLES:,} samples",
        f"{scenario.MAX_STEPS:,} integrator steps",
        f"±{config.MAX_MAGNITUDE:.0e}".replace("e+", "e"),
        "at most one hour" if watchdog.MAX_WALL_TIME_S == 3600 else f"{watchdog.MAX_WALL_TIME_S:g} s",
        f"of 0 or at least {hardware.MIN_RESOLUTION:g}",
        f"a point file at most {readback.MAX_JSON_BYTES / 1e6:g} MB",
        f"a study of at most {spec.MAX_POINTS:,} points (an axis of at most {spec.MAX_AXIS_VALUES:,} values)",
        f"handshake within {runner.CONNECT_TIMEOUT_S:g} s",
        f"its points + {runner.STALL_MARGIN_S:g} s",
    ]
    for module in (spec, scenario, hardware):  # the seeds' range, as the README states it
        assert "[0, 2^32)" in inspect.getsource(module), f"{module.__name__} states no seed range [0, 2^32)"
    stated.append("a whole number in [0, 2^32)")
    flat = " ".join(readme.split())
    missing = [text for text in stated if " ".join(text.split()) not in flat]
    assert not missing, f"README.md does not state: {missing}"
