"""Every command's --out (compare-hardware, predict-hardware, study, force-envelope, drill, contact),
hostile (generated): absent, empty, a regular file, a FIFO, a link to a directory or to a file, a
directory someone else wrote, a path under a file, a study's own directory; with bad inputs (so
nothing runs). Each ends in exit 2 or 4 with exactly one stderr
line, and the folder tree — link targets included — is byte for byte what it was."""

import contextlib
import io
import json
import math
import os

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from kernel_drake.apps import compare_methods_hardware, contact, drill, force_envelope, predict_hardware, run_study

SEEDED = settings(deadline=None, derandomize=True, database=None, suppress_health_check=list(HealthCheck))
KINDS = ["absent", "empty", "file", "fifo", "link_dir", "link_file", "foreign", "under_file", "study"]


def _make(root, kind):
    out = root / "out"
    (root / "elsewhere").mkdir(exist_ok=True)
    (root / "elsewhere" / "users.txt").write_text("a user's file\n")
    if kind == "empty":
        out.mkdir()
    elif kind == "file":
        out.write_text("a user's file\n")
    elif kind == "fifo":
        os.mkfifo(out)
    elif kind == "link_dir":
        os.symlink(root / "elsewhere", out)
    elif kind == "link_file":
        os.symlink(root / "elsewhere" / "users.txt", out)
    elif kind == "foreign":
        out.mkdir()
        (out / "notes.txt").write_text("mine\n")
    elif kind == "under_file":
        out.write_text("a file\n")
        return out / "sub"
    elif kind == "study":
        out.mkdir()
        (out / ".kernel_drake_study").write_text("")
        os.symlink(root / "elsewhere" / "users.txt", out / "summary.md")
    return out


def _tree(root) -> dict:
    found = {}
    for path in sorted(root.rglob("*")):
        key = str(path.relative_to(root))
        if path.is_symlink():
            found[key] = ("link", os.readlink(path))
        elif path.is_fifo():
            found[key] = "fifo"
        elif path.is_file():
            found[key] = path.read_bytes()
        else:
            found[key] = "dir"
    return found


def _commands(out, root):
    bad_study = root / "bad.yaml"
    bad_study.write_text("name: bad\nbase: paper_frontal_push\nmdoe: grid\naxes: []\n")
    return {
        "compare-hardware": (compare_methods_hardware.main, ["--out", str(out), "--draws", "1", "--duration", "1e9"]),
        "predict-hardware": (
            predict_hardware.main,
            ["--out", str(out), "--draws", "0", "--cache", str(root / "c.json")],
        ),
        "study": (run_study.main, [str(bad_study), "--out", str(out)]),
        "force-envelope": (force_envelope.main, ["--out", str(out), "--quick", "--arm", str(root / "no_arm.yaml")]),
        "drill": (drill.main, ["--out", str(out), "--set", "drilling.layers=[]"]),
        "contact": (contact.main, ["--out", str(out), "--set", "kernel.nonsense=1"]),
    }


COMMANDS = ["compare-hardware", "predict-hardware", "study", "force-envelope", "drill", "contact"]


@settings(SEEDED, max_examples=120)
@given(kind=st.sampled_from(KINDS), command=st.sampled_from(COMMANDS))
def test_every_command_refuses_a_hostile_out_or_bad_input_in_one_line_and_changes_nothing(
    tmp_path_factory, kind, command
):
    root = tmp_path_factory.mktemp("out")
    out = _make(root, kind)
    main, argv = _commands(out, root)[command]
    before = _tree(root)
    stderr, stdout = io.StringIO(), io.StringIO()
    with contextlib.redirect_stderr(stderr), contextlib.redirect_stdout(stdout):
        try:
            code = main(argv)
        except SystemExit as stop:  # argparse: a bad argument
            code = stop.code
    lines = stderr.getvalue().strip().splitlines()
    assert code in (2, 4) and len(lines) == 1, (code, stderr.getvalue()[-2000:])
    assert _tree(root) == before, (kind, command)


@pytest.mark.slow
def test_compare_hardware_swaps_its_outputs_in_whole_reuses_its_points_and_writes_through_no_link(tmp_path):
    """compare-hardware writes --out the one way `run` does: staged, swapped in at the end, the point
    store carried over (a rerun runs nothing again); a link in the previous outputs is replaced, its
    target untouched; a FIFO in the point store is left behind, never opened."""
    out, users = tmp_path / "out", tmp_path / "users.txt"
    users.write_text("a user's file\n")
    argv = ["--out", str(out), "--draws", "1", "--duration", "0.55", "--workers", "1"]
    with contextlib.redirect_stdout(io.StringIO()) as first:
        assert compare_methods_hardware.main(argv) == 0
    result = json.loads((out / "results.json").read_text())
    assert len(result["rows"]) == 9 and all(math.isfinite(r["push_ideal_rad"]) for r in result["rows"]), result
    assert "0 on disk, 1 to run" in first.getvalue()
    os.unlink(out / "summary.md")
    os.symlink(users, out / "summary.md")
    study = next((out / "studies").iterdir())
    os.mkfifo(study / "points" / "stray.json")
    with contextlib.redirect_stdout(io.StringIO()) as second:
        assert compare_methods_hardware.main(argv) == 0
    assert second.getvalue().count("1 on disk, 0 to run") == 18, second.getvalue()[-2000:]
    assert users.read_text() == "a user's file\n" and not (out / "summary.md").is_symlink()
    assert not (study / "points" / "stray.json").exists()
    assert json.loads((out / "results.json").read_text()) == result
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "users.txt"]  # no staging left beside it
