"""Hostile study stores: what a study wrote, read back after someone changed it.

Generated cases (hypothesis) over point and timing files — truncated, bytes flipped, any JSON in
their place, one field replaced by any JSON value — each either reads back as written or is
refused with one line naming the file (`StudyStore.rejected`), never a traceback, never a silent
drop; then the regressions: a FIFO, an 8 GB sparse file, a linked marker, a linked points/, and a
rerun that runs again every point whose file was damaged and says so in one line.
"""

import json
import os
import string

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from kernel_drake.outputs import OutputError, write_json
from kernel_drake.readback import ReadBackError, read_json
from kernel_drake.studies.points import check_record, record
from kernel_drake.studies.runner import run_study
from kernel_drake.studies.spec import STATUSES, load_study
from kernel_drake.studies.store import MARKER, StudyStore

from helpers import DIAGRAMS, memory_budget

SEEDED = settings(deadline=None, derandomize=True, database=None, suppress_health_check=list(HealthCheck))
KEY = "0123456789abcdef0123"
SUMMARY = {"scenario": "s", "measured": {"orientation_error_rad": {"max": 0.01}}, "stats": {"stopped_early": None}}
STOPPED = {"at_s": 0.2, "began_s": 0.2, "criterion": "pose_tolerance", "reason": "at t = 0.2 s the tool left"}
RECORDS = [
    record(KEY, "simulate", ["a=1"], "ok", "", SUMMARY),
    record(KEY, "simulate", [], "stopped", "pose_tolerance", {"stats": {"stopped_early": STOPPED}}),
    record(KEY, "simulate", ["pushes[0].peak_N=-1"], "invalid", "pushes[0].peak_N: must be positive", None),
    record(KEY, "simulate", [], "error", "RuntimeError: boom", None),
]
TIMING = {"wall_s": 0.25, "worker": "host:123"}

json_values = st.recursive(
    st.none() | st.booleans() | st.integers(-(2**70), 2**70) | st.floats(allow_nan=False) | st.text(max_size=20),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner, max_size=4),
    max_leaves=12,
)


def _one_line(store: StudyStore, key: str) -> str:
    error = store.rejected[key]
    message = str(error)
    assert "\n" not in message and str(store.path(key).parent) in message, message
    return message


def _store(tmp_path_factory) -> StudyStore:
    store = StudyStore(tmp_path_factory.mktemp("store")).open()
    return store


def _assert_read_or_refused(store: StudyStore, written: dict, timing: dict) -> None:
    """The point reads back as it is on disk, and that is a point file as `record` writes it; or it is refused."""
    found = store.read(KEY)
    if found is None:
        _one_line(store, KEY)
        assert not store.done(KEY)
        return
    data, _ = found
    check_record(data, KEY)  # what is accepted is a point file, whatever was on disk
    assert data["status"] in STATUSES and "\n" not in data["reason"]
    assert store.done(KEY)


@settings(SEEDED, max_examples=300)
@given(which=st.sampled_from(range(len(RECORDS))), cut=st.integers(0, 400), timing_cut=st.none() | st.integers(0, 40))
def test_a_truncated_point_or_timing_file_is_rerun_never_counted_done(tmp_path_factory, which, cut, timing_cut):
    store = _store(tmp_path_factory)
    text = json.dumps(RECORDS[which], indent=2)
    timing = json.dumps(TIMING, indent=2)
    store.path(KEY).write_text(text[:cut])
    store.path(KEY, ".time.json").write_text(timing if timing_cut is None else timing[:timing_cut])
    _assert_read_or_refused(store, RECORDS[which], TIMING)
    whole = cut >= len(text.rstrip()) and (timing_cut is None or timing_cut >= len(timing.rstrip()))
    assert (store.read(KEY) is not None) == whole, (cut, timing_cut)


@settings(SEEDED, max_examples=300)
@given(which=st.sampled_from(range(len(RECORDS))), field=st.sampled_from([*RECORDS[0], "extra"]), value=json_values)
def test_a_point_file_with_any_field_replaced_is_read_as_a_point_file_or_refused(tmp_path_factory, which, field, value):
    store = _store(tmp_path_factory)
    changed = {**RECORDS[which], field: value}
    write_json(store.path(KEY), changed)
    write_json(store.path(KEY, ".time.json"), TIMING)
    _assert_read_or_refused(store, changed, TIMING)


@settings(SEEDED, max_examples=300)
@given(point=json_values, timing=json_values | st.dictionaries(st.sampled_from(["wall_s", "worker"]), json_values))
def test_any_json_in_place_of_a_point_or_its_timing_is_refused_in_one_line(tmp_path_factory, point, timing):
    store = _store(tmp_path_factory)
    write_json(store.path(KEY), point)
    write_json(store.path(KEY, ".time.json"), timing)
    _assert_read_or_refused(store, point, timing)
    assert store.read(KEY) is None or point == RECORDS[0] or isinstance(point, dict)


@settings(SEEDED, max_examples=300)
@given(which=st.sampled_from(range(len(RECORDS))), at=st.integers(0, 10_000), byte=st.integers(0, 255))
def test_a_point_file_with_a_byte_changed_is_a_point_file_or_refused(tmp_path_factory, which, at, byte):
    store = _store(tmp_path_factory)
    data = bytearray(json.dumps(RECORDS[which], indent=2).encode())
    data[at % len(data)] = byte
    store.path(KEY).write_bytes(bytes(data))
    write_json(store.path(KEY, ".time.json"), TIMING)
    _assert_read_or_refused(store, RECORDS[which], TIMING)


@settings(SEEDED, max_examples=150)
@given(status=st.text(string.printable, max_size=30) | st.sampled_from(["pwned\n<script>", "ok\n", " ok", "OK"]))
def test_a_status_that_a_study_does_not_write_never_reaches_results_csv(tmp_path_factory, status):
    store = _store(tmp_path_factory)
    write_json(store.path(KEY), {**RECORDS[0], "status": status})
    write_json(store.path(KEY, ".time.json"), TIMING)
    found = store.read(KEY)
    assert (found is not None) == (status == "ok"), status


def test_a_fifo_or_a_link_in_place_of_a_point_s_file_is_refused_without_waiting(tmp_path):
    store = StudyStore(tmp_path / "s").open()
    write_json(store.path(KEY), RECORDS[0])
    os.mkfifo(store.path(KEY, ".time.json"))  # opening it for reading would wait for a writer
    assert store.read(KEY) is None and "not a regular file" in _one_line(store, KEY)
    with pytest.raises(OutputError, match="not a file a study writes"):
        store.check_replaceable(KEY)
    os.unlink(store.path(KEY, ".time.json"))
    outside = tmp_path / "outside.json"
    write_json(outside, TIMING)
    os.symlink(outside, store.path(KEY, ".time.json"))
    assert store.read(KEY) is None and "cannot open it" in _one_line(store, KEY)
    with pytest.raises(OutputError, match="symbolic link"):
        store.check_replaceable(KEY)


def test_an_8_gb_sparse_point_file_is_refused_by_its_size_without_reading_it(tmp_path):
    store = StudyStore(tmp_path / "s").open()
    with open(store.path(KEY), "wb") as f:
        f.truncate(8 * 1024**3)
    write_json(store.path(KEY, ".time.json"), TIMING)
    with memory_budget(512 * 1024**2):
        assert store.read(KEY) is None
    assert "more than the 10,000,000 allowed" in _one_line(store, KEY)


def test_read_json_refuses_nan_and_deep_nesting_in_one_line(tmp_path):
    for text in ('{"wall_s": NaN, "worker": null}', "[" * 100_000 + "]" * 100_000):
        (tmp_path / "t.json").write_text(text)
        with pytest.raises(ReadBackError) as caught:
            read_json(tmp_path / "t.json")
        assert "\n" not in str(caught.value)


def test_a_linked_marker_or_points_folder_is_refused_and_the_outside_file_untouched(tmp_path):
    store = StudyStore(tmp_path / "s").open()
    outside = tmp_path / "outside.txt"
    outside.write_text("a user's file\n")
    (store.directory / MARKER).unlink()
    os.symlink(outside, store.directory / MARKER)
    with pytest.raises(OutputError, match="symbolic link"):
        store.open()
    assert outside.read_text() == "a user's file\n"
    (store.directory / MARKER).unlink()
    (store.directory / MARKER).write_text("")
    store.points.rmdir()
    os.symlink(tmp_path, store.points)
    with pytest.raises(OutputError, match="not a directory"):
        store.open()


SHORT = ["duration_s=0.2", "log_period_s=0.01", "kernel.period_s=0.1", "pushes[0].start_s=0.05",
         "pushes[0].rise_s=0.05", "pushes[0].hold_s=0.05", "pushes[0].fall_s=0.0"]  # fmt: skip


def test_a_rerun_runs_every_damaged_point_again_and_says_so_in_one_line(tmp_path):
    """The regressions of a study's own files: truncated, `{}`, `[]`, a hostile status; each is run again."""
    study_file = tmp_path / "damaged.yaml"
    overrides = "".join(f"  - {o}\n" for o in SHORT)
    axis = "  - field: pushes[0].peak_N\n    values: [2.0, 4.0, 6.0, 8.0, 10.0]\n"
    study_file.write_text(
        f"name: damaged\nbase: {DIAGRAMS / 'paper_frontal_push.yaml'}\nset:\n{overrides}axes:\n{axis}"
    )
    study, out, lines = load_study(study_file), tmp_path / "out", []
    first = run_study(study, out_dir=out, workers=1, plots=False, log=lines.append, stream=open(os.devnull, "w"))  # noqa: SIM115
    keys = list(first["key"])
    damage = [lambda t: t[: len(t) // 2], lambda t: "{}", lambda t: "[]",
              lambda t: t.replace('"status": "ok"', '"status": "pwned\\n<script>"')]  # fmt: skip
    for key, change in zip(keys, damage):
        path = out / "points" / f"{key}.json"
        path.write_text(change(path.read_text()))
    lines.clear()
    again = run_study(study, out_dir=out, workers=1, plots=False, log=lines.append, stream=open(os.devnull, "w"))  # noqa: SIM115
    assert again.attrs["ran"] == 4 and again.attrs["reused"] == 1, again.attrs
    assert list(again["status"]) == ["ok"] * 5 and list(again["key"]) == keys
    said = [line for line in lines if "run again" in line]
    assert len(said) == 1 and said[0].startswith("4 point files on disk are not as a study writes them"), lines
