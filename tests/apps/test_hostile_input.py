"""Property-based: malformed and hostile scenarios fed to `kernel-drake run`.

Each input either runs (exit 0, outputs written), or exits 2 with one line naming the file, the
field and the reason and writes nothing, or — if it was accepted and the run blew up — exits 3
with its logs up to then. Nothing prints a traceback, raises, or hangs.
"""

import contextlib
import copy
import io
import json
import math
import os
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from kernel_drake.apps import run_scenario

from helpers import memory_budget

BASE = {
    "name": "hostile",
    "duration_s": 0.02,
    "log_period_s": 0.01,
    "arm": {"q0_rad": [0.0, 0.35, 0.7, 0.4, -1.2, 0.65, 0.3]},
    "kernel": {"period_s": 0.01, "anchor": "planned"},
    "servo": {},
    "sensor": {},
    "pushes": [{"direction": "frontal", "peak_N": 10.0, "start_s": 0.0, "rise_s": 0.01, "hold_s": 0.01, "fall_s": 0.0}],
    "simulator": {"integration_scheme": "runge_kutta2", "max_step_size": 0.001, "use_error_control": False},
}

FIELDS = [
    ("log_period_s",),
    ("random_seed",),
    ("name",),
    ("description",),
    ("arm", "model"),
    ("arm", "tool_frame"),
    ("arm", "base_frame"),
    ("arm", "q0_rad"),
    ("kernel", "independent_joints"),
    ("kernel", "rate_rad_per_s"),
    ("kernel", "period_s"),
    ("kernel", "anchor"),
    ("kernel", "min_singular_value"),
    ("kernel", "limit_margin_rad"),
    ("kernel", "manifold_iterations"),
    ("kernel", "integration"),
    ("kernel", "method"),
    ("kernel", "task_gain_per_s"),
    ("kernel", "feedback"),
    ("kernel", "pose_feedback_gain_per_s"),
    ("servo", "period_s"),
    ("servo", "bandwidth_rad_per_s"),
    ("servo", "damping_ratio"),
    ("servo", "correction_gain"),
    ("servo", "m1_per_s2"),
    ("servo", "m2_per_s"),
    ("servo", "m3"),
    ("servo", "gravity_compensation"),
    ("servo", "force_feedforward"),
    ("servo", "null_space_stiffness_ratio"),
    ("sensor", "period_s"),
    ("sensor", "cutoff_hz"),
    ("sensor", "tare"),
    ("sensor", "bias"),
    ("sensor", "noise_std"),
    ("sensor", "range"),
    ("sensor", "fault"),
    ("sensor", "fault_window_s"),
    ("pushes",),
    ("pushes", 0, "direction"),
    ("pushes", 0, "vector"),
    ("pushes", 0, "peak_N"),
    ("pushes", 0, "start_s"),
    ("pushes", 0, "rise_s"),
    ("pushes", 0, "hold_s"),
    ("pushes", 0, "fall_s"),
    ("pushes", 0, "point_m"),
    ("stop", "criterion"),
    ("stop", "max_saturation_s"),
    ("stop", "source_holds"),
    ("simulator", "integration_scheme"),
    ("simulator", "max_step_size"),
    ("simulator", "accuracy"),
    ("simulator", "use_error_control"),
    ("simulator", "target_realtime_rate"),
    ("simulator", "start_time"),
    ("arm", "unknown_key"),
    ("kernel", "surprise"),
    ("bogus",),
]

numbers = st.one_of(
    st.sampled_from(
        [0.0, -0.0, -1.0, 1e-300, 1e-12, 1e-5, 1e9, 1e308, -1e308, math.nan, math.inf, -math.inf, 0.5, 2.0]
    ),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(-(10**6), 10**6),
)
words = st.one_of(
    st.sampled_from(
        [
            "",
            "sideways",
            "planned",
            "measured",
            "projected",
            "midpoint",
            "pseudoinverse",
            "stuck",
            "dropout",
            "none",
            "last_link",
            "runge_kutta3",
            "cenic",
            "joint7",
            "joint9",
            "nowhere.urdf",
            "../models/vs6354b_7dof.urdf",
            "/dev/null",
            "tool",
            "base_link",
            "left",
            "below",
            "vector",
            "held",
            "ⅹ",
            "a" * 300,
        ]
    ),
    st.text(max_size=20),
)
hostile = st.one_of(
    st.none(),
    st.booleans(),
    numbers,
    words,
    st.lists(numbers, max_size=9),
    st.lists(words, max_size=3),
    st.dictionaries(st.text(max_size=6), numbers, max_size=3),
    st.lists(
        st.dictionaries(st.sampled_from(["direction", "peak_N", "vector", "oops"]), numbers | words, max_size=3),
        max_size=2,
    ),
)


# A valid long duration is a long run, not a hang (validation caps it at 1e6 servo samples):
# durations are drawn from hostile values and short valid ones only, to keep the suite bounded.
hostile_duration = st.one_of(
    st.sampled_from(
        [
            0.0,
            -1.0,
            math.nan,
            math.inf,
            -math.inf,
            1e9,
            1e6,
            1001.0,
            1e-300,
            1e-6,
            0.01,
            0.05,
            "soon",
            [1.0],
            None,
            True,
            {"s": 1},
        ]
    ),
    st.floats(min_value=-1e12, max_value=0.05),
)
mutation = st.one_of(st.tuples(st.sampled_from(FIELDS), hostile), st.tuples(st.just(("duration_s",)), hostile_duration))


def set_path(tree, path, value):
    """tree[path] = value where the path still exists (an earlier mutation may have replaced a branch)."""
    node = tree
    for key in path[:-1]:
        if isinstance(node, dict):
            node = node.setdefault(key, {})
        elif isinstance(node, list) and isinstance(key, int) and len(node) > key:
            node = node[key]
        else:
            return
    last = path[-1]
    if isinstance(node, dict) or (isinstance(node, list) and isinstance(last, int) and len(node) > last):
        node[last] = value


def run_main(path: Path, out: Path):
    """run_scenario's main in this process, within a 2 GiB memory budget."""
    stdout, stderr = io.StringIO(), io.StringIO()
    start = time.perf_counter()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr), memory_budget():
        code = run_scenario.main([str(path), "--out", str(out)])
    return code, stdout.getvalue(), stderr.getvalue(), time.perf_counter() - start


def check_outcome(path, out, code, stderr, elapsed):
    """One outcome of the exit-code table: a short line naming the file, nothing written for bad input
    (`elapsed`, the wall time, is not judged: CI machines are shared)."""
    assert "Traceback" not in stderr
    assert code in (0, 2, 3), (code, stderr)
    if code in (2, 3):
        lines = stderr.strip().splitlines()
        assert len(lines) == 1, stderr
        assert len(lines[0]) <= 500, f"an error line of {len(lines[0])} characters"
        assert str(path) in lines[0], lines[0]
    if code == 2:
        # "<prog>: <file>: <field>: <reason>" — at least the file and a reason after it.
        assert stderr.count(": ") >= 2, stderr
        assert not out.exists(), "nothing written for bad input"
    elif code == 3:
        assert json.loads((out / "summary.json").read_text())["stats"]["stopped_early"]
        assert (out / "logs.npz").exists()
    else:
        summary = json.loads((out / "summary.json").read_text())
        assert summary["scenario"] is not None
        assert np.isfinite(np.load(out / "logs.npz")["q_rad"]).all(), "exit 0 means finite results"
    assert "NaN" not in (out / "summary.json").read_text() if out.exists() else True


@settings(max_examples=500, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(mutation, min_size=1, max_size=3))
def test_hostile_field_values(tmp_path_factory, mutations):
    check_mutated(BASE, mutations, tmp_path_factory.mktemp("hostile"))


def check_mutated(base: dict, mutations, folder) -> None:
    """`base` with each (path, value) of `mutations` set, written as a scenario in `folder` and run:
    it runs or fails in one line (`check_outcome`); a value YAML cannot write is skipped."""
    tree = copy.deepcopy(base)
    for path, value in mutations:
        set_path(tree, path, value)
    path = folder / "scenario.yaml"
    try:
        path.write_text(yaml.safe_dump(tree, allow_unicode=True))
    except (ValueError, yaml.YAMLError):
        return
    out = folder / "out"
    code, _, stderr, elapsed = run_main(path, out)
    check_outcome(path, out, code, stderr, elapsed)


@settings(max_examples=200, deadline=None, derandomize=True)
@given(
    st.one_of(
        st.text(max_size=200),
        st.binary(max_size=200).map(lambda b: b.decode("latin-1")),
        st.sampled_from(
            [
                "",
                "---",
                "- 1\n- 2",
                "duration_s: !!python/object:os.system ls",
                "{duration_s: 1",
                "arm: {q0_rad: [.nan, .inf]}",
                "pushes: [[1, 2]]",
                "kernel:\n  anchor: [measured]",
                "\x00\x01",
                "duration_s: 1e-6\nlog_period_s: 1e-6",
            ]
        ),
    )
)
def test_hostile_raw_text(tmp_path_factory, text):
    folder = tmp_path_factory.mktemp("raw")
    path = folder / "scenario.yaml"
    path.write_bytes(text.encode("utf-8", errors="replace"))
    out = folder / "out"
    code, _, stderr, elapsed = run_main(path, out)
    if code == 0:
        # An empty or defaults-only text runs the default 3 s scenario: fine, but say so.
        assert json.loads((out / "summary.json").read_text())["duration_s"] > 0
    check_outcome(path, out, code, stderr, elapsed)


def test_a_missing_or_unreadable_file(tmp_path):
    for path in (tmp_path / "absent.yaml", tmp_path):
        code, _, stderr, _ = run_main(path, tmp_path / "out")
        assert code == 2 and str(path) in stderr and len(stderr.strip().splitlines()) == 1, stderr


# One regression per class of the issue "Nothing hostile gets through" (scenario YAML), each through
# run_scenario: exit 2 with one short line naming the file (and the field where there is one).
ALIAS_BOMB = 'a0: &a0 ["x", "x", "x", "x", "x", "x", "x", "x", "x"]\n' + "".join(
    f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 9)}]\n" for i in range(1, 9)
)
REGRESSIONS = {
    "nested_3000_deep": ("arm: {q0_rad: " + "[" * 3000 + "]" * 3000 + "}", "nested deeper"),
    "integer_401_digits": ("duration_s: " + "9" * 401, "duration_s: expected a float"),
    "integer_5001_digits": ("duration_s: " + "9" * 5001, "digits"),
    "duplicate_key": ("pushes: [{}]\npushes: []\n", "duplicate key 'pushes'"),
    "alias_bomb_in_free_text": (ALIAS_BOMB + "description: *a8\n", "aliases counted at each use"),
    "alias_bomb_in_a_list": (ALIAS_BOMB + "arm: {q0_rad: *a8}\n", "aliases counted at each use"),
    "long_q0": ("arm: {q0_rad: [" + ", ".join(["0.1"] * 50_000) + "]}", "arm.q0_rad: 50,000 values"),
    "tiny_push_vector": ("pushes: [{direction: vector, vector: [1.0e-300, 0, 0]}]", "pushes[0].vector"),
    "a_push_of_nan": ("pushes: [{peak_N: .nan}]", "pushes[0].peak_N: must be finite"),
    "unknown_with_a_close_name": ("kernel: {anchr: planned}", "did you mean 'anchor'"),
}


@pytest.mark.parametrize("name", sorted(REGRESSIONS))
def test_each_class_of_hostile_yaml_is_one_short_line(tmp_path, name):
    text, expected = REGRESSIONS[name]
    path = tmp_path / f"{name}.yaml"
    path.write_text(text)
    out = tmp_path / "out"
    code, _, stderr, elapsed = run_main(path, out)
    check_outcome(path, out, code, stderr, elapsed)
    assert code == 2 and expected in stderr, stderr


@pytest.mark.parametrize("size", ["100 MB", "6 GB sparse"])
def test_an_oversized_scenario_is_refused_before_it_is_read(tmp_path, size):
    path = tmp_path / "big.yaml"
    with open(path, "wb") as f:
        if size == "100 MB":
            f.write(b"description: '" + b"x" * 100_000_000 + b"'\n")
        else:
            f.truncate(6 * 1024**3)
    code, _, stderr, elapsed = run_main(path, tmp_path / "out")
    check_outcome(path, tmp_path / "out", code, stderr, elapsed)
    assert code == 2 and "bytes, more than" in stderr, stderr  # refused on its size, before reading


def test_a_fifo_or_a_device_as_the_scenario_is_refused_without_reading_it(tmp_path):
    fifo = tmp_path / "scenario.yaml"
    os.mkfifo(fifo)
    for path in (fifo, Path("/dev/zero")):
        code, _, stderr, _ = run_main(path, tmp_path / "out")
        assert code == 2 and "not a regular file" in stderr, stderr
