"""Hostile scenarios shared by the hostile suites (tests/apps/test_hostile_input.py and the drilling
tests): the base scenario, its fields, hypothesis strategies of hostile values, running
`kernel-drake run` in this process and judging its outcome."""

import contextlib
import copy
import io
import json
import math
import time
from pathlib import Path

import numpy as np
import yaml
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
