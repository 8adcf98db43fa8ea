"""The command line answers before pydrake's plants and systems load: every command's `--help`,
`list`, `show` and every input error found before a diagram is built import none of the heavy
modules (a module-import check: deterministic, where a wall-clock bound is not;
`python -m benchmarks.command_line` gives the times)."""

import json
import subprocess
import sys
import textwrap

import pytest

from kernel_drake.apps import COMMANDS

from helpers import DIAGRAMS, ROOT

# What building and running a diagram needs, and nothing before it may import.
HEAVY = ("pydrake.multibody.plant", "pydrake.multibody.tree", "pydrake.systems.framework", "pydrake.systems.analysis",
         "pydrake.geometry", "scipy", "matplotlib", "dask", "pandas", "kernel_drake.sim.builder")  # fmt: skip

# Each case in a process forked from one that imported only the command's dispatcher: (arguments, exit code).
CHILDREN = textwrap.dedent(
    """
    import contextlib, json, os, sys
    from kernel_drake.apps import main
    HEAVY, cases = json.loads(sys.argv[1]), json.loads(sys.argv[2])
    for args in cases:
        read, write = os.pipe()
        if os.fork() == 0:
            os.close(read)
            with open(os.devnull, "w") as null, contextlib.redirect_stdout(null), contextlib.redirect_stderr(null):
                try:
                    code = main(args)
                except SystemExit as stop:
                    code = stop.code
            os.write(write, json.dumps([code, [m for m in HEAVY if m in sys.modules]]).encode())
            os._exit(0)
        os.close(write)
        with os.fdopen(read) as answer:
            print(json.dumps([args, *json.loads(answer.read())]))
        os.wait()
    """
)


def _outcomes(cases) -> dict:
    """{arguments: (exit code, heavy modules imported)} of each case (a list of arguments)."""
    result = subprocess.run([sys.executable, "-c", CHILDREN, json.dumps(HEAVY), json.dumps(cases)], cwd=ROOT,
                            capture_output=True, text=True, timeout=600)  # fmt: skip
    assert result.returncode == 0, result.stderr[-2000:]
    return {tuple(args): (code, heavy) for args, code, heavy in map(json.loads, result.stdout.splitlines())}


@pytest.fixture(scope="module")
def bad_inputs(tmp_path_factory):
    """(a scenario file with a bad field, a file where --out wants a folder)."""
    folder = tmp_path_factory.mktemp("inputs")
    bad = folder / "bad.yaml"
    bad.write_text((DIAGRAMS / "paper_frontal_push.yaml").read_text() + "\nkernel: {anchor: nowhere}\n")
    blocker = folder / "a_file"
    blocker.write_text("")
    return str(bad), str(blocker)


STUDY = """name: tiny
base: {base}
axes:
  - field: {field}
    values: [5.0, 10.0]
metrics: [{metric}]
mode: {mode}
"""
BAD_STUDIES = {  # what is wrong with each: a field path of an axis, a metric path, a choice
    "axis": {"field": "pushes[0].peek_N", "metric": "deviation.orientation_rad.max", "mode": "grid"},
    "metric": {"field": "pushes[0].peak_N", "metric": "tracking_eror_rad.rms", "mode": "grid"},
    "mode": {"field": "pushes[0].peak_N", "metric": "deviation.orientation_rad.max", "mode": "grud"},
}


@pytest.fixture(scope="module")
def bad_studies(tmp_path_factory) -> dict:
    """{what is wrong: a study file with that mistake}, and "good": one without."""
    folder = tmp_path_factory.mktemp("studies")
    base = DIAGRAMS / "paper_frontal_push.yaml"
    good = {"field": "pushes[0].peak_N", "metric": "deviation.orientation_rad.max", "mode": "grid"}
    files = {}
    for name, fields in {**BAD_STUDIES, "good": good}.items():
        files[name] = folder / f"{name}.yaml"
        files[name].write_text(STUDY.format(base=base, **fields))
    return {name: str(path) for name, path in files.items()}


def test_every_help_list_and_show_answers_without_the_heavy_modules():
    cases = [[name, "--help"] for name in COMMANDS] + [["--help"], ["--version"], ["list"], ["list", "studies"],
             ["show", "paper_frontal_push"], ["show", "paper_push_left", "--set", "pushes[0].peak_N=20"]]  # fmt: skip
    outcomes = _outcomes(cases)
    assert len(outcomes) == len(cases)
    for args, (code, heavy) in outcomes.items():
        assert code == 0, args
        assert heavy == [], f"{' '.join(args)} imported {heavy}"


def test_every_input_error_before_a_diagram_is_said_without_the_heavy_modules(bad_inputs, bad_studies):
    bad, blocker = bad_inputs
    cases = {
        ("run", "nosuch"): 2,
        ("run", "paper_frontal_push", "--set", "pushes[0].peak_n=20"): 2,
        ("run", "paper_frontal_push", "--set", "kernel.period_s=-1"): 2,
        ("run", bad): 2,
        ("run", "paper_frontal_push", "--out", blocker): 4,
        ("run", "paper_frontal_push", "--bogus"): 2,
        ("show", "paper_frontal_push", "--set", "kernel.anchr=planned"): 2,
        ("show", bad): 2,
        ("validate", bad): 2,
        ("validate", "nosuch"): 2,
        ("plot", "nosuch"): 2,
        ("plot", blocker): 2,
        ("record", "nosuch"): 2,
        ("record", "paper_frontal_push", "--out", blocker): 4,
        ("record", "paper_frontal_push", "--out", "x.html"): 2,
        ("reproduce", "--set", "pushes[0].peak_n=3"): 2,
        ("reproduce", "--out", blocker): 4,
        ("compare", "--set", "kernel.anchr=planned"): 2,
        ("compare", "--out", blocker): 4,
        ("online", "--out", blocker): 4,
        ("singular", bad): 2,
        ("study", "nosuch"): 2,
        **{("study", bad_studies[name]): 2 for name in BAD_STUDIES},
        ("study", bad_studies["good"], "--set", "pushes[0].peak_n=3"): 2,
        ("study", bad_studies["good"], "--workers", "0"): 2,
        ("best-posture", bad, "--force", "1", "0", "0"): 2,
        ("force-aware", bad): 2,
        ("compare", "--methods", "nosuch"): 2,
        ("force-envelope", "--methods", "nosuch"): 2,
        ("drill", "--scenarios", bad): 2,
        ("contact", "--scenarios", "nosuch"): 2,
    }
    outcomes = _outcomes([list(args) for args in cases])
    for args, expected in cases.items():
        code, heavy = outcomes[args]
        assert code == expected, args
        assert heavy == [], f"{' '.join(args)} imported {heavy}"
