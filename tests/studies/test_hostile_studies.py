"""Hostile studies: expansions at the bounds, seeds out of range, schedulers that never answer.

Generated cases (hypothesis): study files with one to three axes of any kind (values, range,
logrange, directions) whose sizes sit at and around the bounds (0, 1, 2, `MAX_AXIS_VALUES`, one
more), in every mode; each is one `StudyError` line naming the field, or it expands — small ones
here, point by point, to exactly the number of points the mode says. Then the regressions: a
negative `postures.seed`, a progress line while a study expands or draws postures, the keys of
the shared expansion against the full loader, a scheduler on 127.0.0.1 that accepts the connection
and never answers (bounded: the server is closed by the test), and a real `dask worker` stopped
(SIGSTOP) under a study (bounded by --point-timeout; the processes are killed by the fixture).
"""

import json
import os
import signal
import socket
import threading

import pandas as pd
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from kernel_drake.config import ConfigError, attached
from kernel_drake.studies import points as study_points
from kernel_drake.studies.points import combinations, expand
from kernel_drake.studies.runner import cluster_client, run_study
from kernel_drake.studies.spec import MAX_AXIS_VALUES, MAX_POINTS, StudyError, loads_study

from helpers import DIAGRAMS, local_dask, run_script

SEEDED = settings(deadline=None, derandomize=True, database=None, suppress_health_check=list(HealthCheck))
BASE = DIAGRAMS / "paper_frontal_push.yaml"
FIELDS = ["pushes[0].peak_N", "servo.bandwidth_rad_per_s", "kernel.rate_rad_per_s", "duration_s", "pushes[0].vector"]
SCENARIO = study_points.loads_scenario(BASE.read_text(), source=str(BASE))
SIZES = st.sampled_from([0, 1, 2, 3, MAX_AXIS_VALUES, MAX_AXIS_VALUES + 1, -1])


@st.composite
def axes(draw):
    count = draw(st.integers(1, 3))
    fields = draw(st.permutations(FIELDS))[:count]
    out = []
    for field in fields:
        kind, size = draw(st.sampled_from(["values", "range", "logrange", "directions"])), draw(SIZES)
        if kind == "values":
            values = (
                draw(st.lists(st.floats(-1e3, 1e3) | st.text(max_size=3), min_size=max(size, 0), max_size=max(size, 0)))
                if size <= 3
                else [1.0] * size
            )
            out.append({"field": field, "values": values})
        elif kind == "directions":
            out.append({"field": field, "directions": {"count": size}})
        else:
            start, stop = draw(st.sampled_from([(1.0, 10.0), (0.0, 1.0), (-1.0, 1.0), (1e-12, 1e12)]))
            out.append({"field": field, kind: {"start": start, "stop": stop, "num": size}})
    return out


def _expected(mode: str, sizes: list[int], samples: int) -> int:
    if mode == "random":
        return samples
    return min(sizes) if mode == "zip" else __import__("math").prod(sizes)


@settings(SEEDED, max_examples=250)
@given(axes=axes(), mode=st.sampled_from(["grid", "zip", "random"]), samples=st.sampled_from([0, 1, 3, MAX_POINTS, MAX_POINTS + 1]),
       seed=st.sampled_from([0, 2**32 - 1, 2**32, -1]))  # fmt: skip
def test_a_study_at_its_bounds_is_one_line_or_expands_to_its_points(tmp_path_factory, axes, mode, samples, seed):
    tree = {"name": "bounds", "base": str(BASE), "mode": mode, "seed": seed, "axes": axes,
            "set": ["duration_s=0.05", "log_period_s=0.01"]}  # fmt: skip
    if mode == "random":
        tree["samples"] = samples
    try:
        study = loads_study(yaml.safe_dump(tree), source="<bounds>", directory=tmp_path_factory.getbasetemp())
        with attached("<bounds>"):  # as `expand` reads it
            combos = combinations(study, SCENARIO) if mode != "random" or samples <= 3 else None
    except StudyError as error:
        assert "\n" not in str(error) and str(error).startswith("<bounds>: "), str(error)
        return
    sizes = [len(study_points.axis_values(a, SCENARIO)) for a in study.axes]
    assert all(1 <= n <= MAX_AXIS_VALUES for n in sizes) and 0 <= seed < 2**32
    if combos is None:
        return
    assert len(combos) == _expected(mode, sizes, samples) <= MAX_POINTS
    if len(combos) <= 4:
        found = expand(study)
        assert len(found) == len(combos)
        assert all(p.task is not None or (p.reason and "\n" not in p.reason) for p in found)


def test_a_negative_postures_seed_is_one_line_exit_2(tmp_path):
    study = tmp_path / "seed.yaml"
    study.write_text(f"name: seed\nbase: {BASE}\naxes:\n  - field: arm.q0_rad\n    postures: {{count: 2, seed: -1}}\n")
    result = run_script("run_study", study, "--out", tmp_path / "out")
    lines = result.stderr.strip().splitlines()
    assert result.returncode == 2 and len(lines) == 1, result.stderr[-2000:]
    assert "axes[0].postures.seed: must be a whole number in [0, 2^32), got -1" in lines[0], lines[0]
    assert not (tmp_path / "out").exists()


def test_expanding_a_study_says_how_far_it_is(monkeypatch, tmp_path):
    monkeypatch.setattr(study_points, "PROGRESS_EVERY_S", 0.0)
    text = f"name: long\nbase: {BASE}\naxes:\n  - field: pushes[0].peak_N\n    range: {{start: 1, stop: 20, num: 5}}\n"
    lines = []
    found = expand(loads_study(text, source="<long>", directory=tmp_path), log=lines.append)
    assert len(found) == 5 and len(lines) >= 4, lines
    assert lines[-1].startswith("study long: resolved 4 of 5 points in "), lines


def test_drawing_postures_says_how_far_it_is(monkeypatch, tmp_path):
    monkeypatch.setattr(study_points, "PROGRESS_EVERY_S", 0.0)
    text = f"name: drawn\nbase: {BASE}\naxes:\n  - field: arm.q0_rad\n    postures: {{kind: regular, count: 3}}\n"
    lines = []
    found = expand(loads_study(text, source="<drawn>", directory=tmp_path), log=lines.append)
    assert len(found) == 3 and all(p.task is not None for p in found), [p.reason for p in found]
    drawn = [line for line in lines if " drew " in line]
    assert [line.split(" in ")[0] for line in drawn] == [f"study drawn: drew {i} of 3 postures" for i in (1, 2, 3)]


def test_a_point_s_key_and_reason_are_the_full_loader_s(tmp_path):
    """The expansion shares the sections its points have in common; each point's key and reason are
    still those of the scenario a worker loads on its own, and a scenario loaded after it is its own."""
    axes = [{"field": "pushes[0].peak_N", "values": [5.0, -1.0, 10, 5.0]},
            {"field": "kernel.anchor", "values": ["planned", "projected", "nowhere"]},
            {"field": "arm.q0_rad", "values": [[0.0, 0.3, 0.5, 0.6, 0.8, 0.5, 0.5], [0.1] * 7, [0.1] * 3]}]  # fmt: skip
    tree = {"name": "shared", "base": str(BASE), "axes": axes, "set": ["duration_s=0.05", "log_period_s=0.01"]}
    found = expand(loads_study(yaml.safe_dump(tree), source="<shared>", directory=tmp_path))
    assert len(found) == 36 and 0 < sum(p.task is None for p in found) < 36
    for point in found:
        try:
            scenario = study_points.loads_scenario(BASE.read_text(), source=str(BASE), overrides=point.overrides)
        except ConfigError as error:  # the reason the point holds
            assert point.task is None and point.reason == " ".join(str(error).split())[:1000], point.reason
            continue
        assert point.task is not None and point.key == study_points.point_key(scenario, "simulate"), point.values
    loaded = study_points.loads_scenario(BASE.read_text(), source=str(BASE), overrides=found[0].overrides)
    loaded.pushes[0].peak_N, loaded.arm.q0_rad[0] = 99.0, 9.0  # a loaded scenario is a copy: the next is not changed
    again = expand(loads_study(yaml.safe_dump(tree), source="<shared>", directory=tmp_path))
    assert [p.key for p in again] == [p.key for p in found]


@pytest.fixture
def silent_server():
    """A TCP server on 127.0.0.1 that accepts connections and never answers; closed after the test."""
    server = socket.create_server(("127.0.0.1", 0))
    accepted, stop = [], threading.Event()

    def serve():
        server.settimeout(0.1)
        while not stop.is_set():
            try:
                accepted.append(server.accept()[0])
            except OSError:
                continue

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    yield f"tcp://127.0.0.1:{server.getsockname()[1]}"
    stop.set()
    thread.join(timeout=5)
    for conn in accepted:
        conn.close()
    server.close()


def test_a_scheduler_that_accepts_and_never_answers_is_one_line_within_the_deadline(silent_server):
    with pytest.raises(StudyError) as caught, cluster_client(scheduler=silent_server, timeout_s=1.0):
        pass
    assert str(caught.value) == f"--scheduler {silent_server}: no Dask handshake within 1 s"


def test_a_closed_port_is_one_line(silent_server):
    probe = socket.create_server(("127.0.0.1", 0))
    address = f"tcp://127.0.0.1:{probe.getsockname()[1]}"
    probe.close()
    with (
        pytest.raises(StudyError, match="cannot connect: Connection refused"),
        cluster_client(scheduler=address, timeout_s=1.0),
    ):
        pass


@pytest.fixture
def one_worker(tmp_path):
    """A `dask scheduler` and one `dask worker` on 127.0.0.1; (address, the worker's process group,
    which SIGSTOP stops whole)."""
    with local_dask(tmp_path, 1) as (address, processes):
        yield address, processes[1].pid


@pytest.mark.slow
def test_a_stopped_worker_ends_the_study_within_its_point_timeout_in_one_line_exit_3(one_worker, tmp_path):
    address, worker_group = one_worker
    short = ["duration_s=0.2", "log_period_s=0.01", "kernel.period_s=0.1"]
    axes = "axes:\n  - field: pushes[0].peak_N\n    values: [%s]\n"
    head = f"name: stall\nbase: {BASE}\nset: {json.dumps(short)}\n"
    first, study = tmp_path / "first.yaml", tmp_path / "stall.yaml"
    first.write_text(head + axes % "5.0, 6.0")
    study.write_text(head + axes % "5.0, 6.0, 7.0, 8.0")
    quiet = {"log": lambda *_: None, "stream": open(os.devnull, "w")}  # noqa: SIM115
    done = run_study(first, scheduler=address, out_dir=tmp_path / "out", plots=False, **quiet)
    assert list(done["status"]) == ["ok", "ok"]
    os.killpg(worker_group, signal.SIGSTOP)  # the worker (and its nanny) stop answering
    result = run_script("run_study", study, "--out", tmp_path / "out", "--scheduler", address, "--point-timeout", 3,
                        "--no-plots", timeout=120)  # fmt: skip
    lines = result.stderr.strip().splitlines()
    assert result.returncode == 3 and len(lines) == 1, result.stderr[-2000:]
    assert "no point finished in 3 s (--point-timeout)" in lines[0] and "0 of the 2 points" in lines[0], lines[0]
    table = pd.read_csv(tmp_path / "out" / "results.csv")
    assert sorted(table["pushes[0].peak_N"]) == [5.0, 6.0] and set(table["status"]) == {"ok"}
