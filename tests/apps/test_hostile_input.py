"""Property-based: malformed and hostile scenarios fed to `kernel-drake run`.

Each input either runs (exit 0, outputs written), or exits 2 with one line naming the file, the
field and the reason and writes nothing, or — if it was accepted and the run blew up — exits 3
with its logs up to then. Nothing prints a traceback, raises, or hangs.
"""

import json
import os
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hostile import BASE, check_mutated, check_outcome, mutation, run_main


@settings(max_examples=500, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(mutation, min_size=1, max_size=3))
def test_hostile_field_values(tmp_path_factory, mutations):
    check_mutated(BASE, mutations, tmp_path_factory.mktemp("hostile"))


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
