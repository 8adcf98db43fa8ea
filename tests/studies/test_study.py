"""Studies (kernel_drake.studies.spec, study_points, study_store, study_dask, study_plots): the study file and
its errors, axes to points, a study on a 2-worker LocalCluster with every status, resuming, byte-identical
point files on 1 and 2 workers and alone, a study submitted by address to a `dask scheduler` with two
`dask worker` processes (127.0.0.1 only), a worker killed mid-study, Ctrl-C and a rerun, and the
start-posture sensitivity through the study machinery. Every Dask process is started here and stopped
by a fixture finalizer or a `with` block, with bounded timeouts."""

import json
import os
import signal
import subprocess
import threading
import time

import numpy as np
import pandas as pd
import pytest

from kernel_drake.config import ConfigError
from kernel_drake.experiments.study_evaluations import STUDY_EVALUATIONS
from kernel_drake.studies.points import expand, run_point, sphere_directions, status_of
from kernel_drake.studies.runner import cluster_client, run_study
from kernel_drake.studies.spec import STUDIES_DIR, load_study, loads_study, study_file
from kernel_drake.studies.store import StudyStore

import helpers
from helpers import DIAGRAMS, app_command

dask_processes = helpers.dask_processes  # the fixture (tests/helpers.py), shared with the commands' tests

BASE = DIAGRAMS / "paper_frontal_push.yaml"
# A short version of the frontal push (0.4 s, a push of 0.1-0.4 s): about 0.1 s per point.
SHORT = ["duration_s=0.4", "log_period_s=0.01", "kernel.period_s=0.2", "pushes[0].start_s=0.1",
         "pushes[0].rise_s=0.1", "pushes[0].hold_s=0.1", "pushes[0].fall_s=0.1"]  # fmt: skip
LOOPBACK = "127.0.0.1:0"  # a LocalCluster's HTTP server (dashboard) on a free port of 127.0.0.1
QUIET = {"log": lambda *_: None, "stream": open(os.devnull, "w")}  # noqa: SIM115 (closed at exit)


def study_text(name: str, axes: str, *, mode: str = "grid", extra: str = "", base=BASE, set_=SHORT) -> str:
    overrides = "".join(f"  - {o}\n" for o in set_)
    return f"name: {name}\nbase: {base}\nmode: {mode}\n{extra}set:\n{overrides}axes:\n{axes}"


def make_study(tmp_path, name: str, axes: str, **kwargs):
    path = tmp_path / f"{name}.yaml"
    path.write_text(study_text(name, axes, **kwargs))
    return load_study(path)


def point_files(directory) -> dict:
    """{name: bytes} of the point files (not the timing) in a study's points/."""
    return {p.name: p.read_bytes() for p in (directory / "points").glob("*.json") if not p.name.endswith(".time.json")}


# Every status, one point each (zip): ok; invalid when resolved (a negative push); blew_up (a push of
# 1e6 N, the joint checks off); invalid on the worker (a bandwidth too fast for the servo's sample rate,
# which only the build checks); stopped (an orientation tolerance of 1 mrad).
EVERY_STATUS = """\
  - field: pushes[0].peak_N
    values: [10.0, -1.0, 1.0e6, 10.0, 10.0]
  - field: servo.bandwidth_rad_per_s
    values: [40.0, 40.0, 40.0, 1500.0, 40.0]
  - field: stop.max_orientation_error_rad
    values: [0.0, 0.0, 0.0, 0.0, 0.001]
"""
EXPECTED_STATUS = ["ok", "invalid", "blew_up", "invalid", "stopped"]
NO_LIMITS = [*SHORT, "stop.velocity_limits=false", "stop.joint_ranges=false"]


@pytest.fixture(scope="module")
def client():
    """A 2-worker LocalCluster (127.0.0.1), closed at the end of the module."""
    with cluster_client(workers=2, dashboard_address=LOOPBACK) as c:
        yield c


@pytest.fixture(scope="module")
def every_status(client, tmp_path_factory):
    """(study, table, out dir) of the every-status study run on the 2-worker cluster."""
    tmp = tmp_path_factory.mktemp("every_status")
    study = make_study(tmp, "every_status", EVERY_STATUS, mode="zip", set_=NO_LIMITS)
    table = run_study(study, client=client, out_dir=tmp / "out", **QUIET)
    return study, table, tmp / "out"


# --------------------------------------------------------------------------------------------
# The study file and its points (no Dask)
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("text", "says"),
    [
        (study_text("s", "  - field: pushes[0].peak_N\n    values: [1.0]\n", extra="mdoe: grid\n"), "mdoe: unknown field (did you mean 'mode'?)"),
        (study_text("s", "  - field: pushes[0].peek_N\n    values: [1.0]\n"), "axes[0].field: pushes[0].peek_N: unknown field 'peek_N'"),
        (study_text("s", "  - field: duration_s[0]\n    values: [1.0]\n"), "axes[0].field: duration_s is not a list"),
        (study_text("s", "  - field: duration_s\n    values: [1.0]\n    range: {start: 1, stop: 2, num: 3}\n"), "axes[0]: give exactly one of"),
        (study_text("s", "  - field: duration_s\n    range: {start: 1, stop: 2, num: 0}\n"), "axes[0].range: between 1 and"),
        (study_text("s", "  - field: duration_s\n    logrange: {start: 0, stop: 2, num: 3}\n"), "axes[0].logrange.start: must be positive"),
        (study_text("s", "  - field: duration_s\n    values: [1.0]\n", mode="random"), "samples: random mode draws 1 to"),
        (study_text("s", "  - field: duration_s\n    values: [1.0]\n", mode="sweep"), "mode: unknown 'sweep'"),
        (study_text("s", "  - field: duration_s\n    values: [1.0]\n", set_=["kernel.anchr=planned"]), "kernel.anchr: unknown field"),
        (study_text("no/slash", "  - field: duration_s\n    values: [1.0]\n"), "name: 'no/slash'"),
        (study_text("s", "  - field: duration_s\n    values: [1.0]\n", base="nowhere.yaml"), "base: nowhere.yaml: file not found (tried "),
    ],
)  # fmt: skip
def test_a_bad_study_file_is_one_line_naming_the_field(tmp_path, text, says):
    with pytest.raises(ConfigError) as failure:  # a StudyError, or the base scenario's ScenarioError
        loads_study(text, source="s.yaml", directory=tmp_path)
    message = str(failure.value)
    assert says in message, message
    assert "\n" not in message


def test_base_is_a_file_beside_the_study_first_then_a_shipped_name_with_or_without_yaml(tmp_path):
    axes = "  - field: duration_s\n    values: [0.1]\n"
    for base in ("paper_frontal_push.yaml", "paper_frontal_push"):  # a study outside diagrams/
        study = loads_study(study_text("s", axes, base=base), source="s.yaml", directory=tmp_path)
        assert study.base_path == str(BASE.resolve()), (base, study.base_path)
    local = tmp_path / "paper_frontal_push.yaml"  # a file beside the study wins over the shipped one
    local.write_text(BASE.read_text())
    study = loads_study(study_text("s", axes, base="paper_frontal_push.yaml"), source="s.yaml", directory=tmp_path)
    assert study.base_path == str(local.resolve()), study.base_path
    with pytest.raises(ConfigError) as failure:  # nowhere: one line, the file, the field, the places tried
        loads_study(study_text("s", axes, base="nowhere.yaml"), source="s.yaml", directory=tmp_path)
    message = str(failure.value)
    tried = [str(tmp_path / "nowhere.yaml"), str(STUDIES_DIR.parent / "nowhere.yaml")]
    assert message.startswith("s.yaml: base: nowhere.yaml: file not found") and "\n" not in message, message
    assert all(place in message for place in tried), message


def test_a_study_name_found_nowhere_names_the_places_tried_and_the_closest_shipped(tmp_path):
    with helpers.working_directory(tmp_path), pytest.raises(ConfigError) as failure:
        study_file("push_direction")
    message = str(failure.value)
    assert message.startswith("push_direction: file not found (tried ") and "\n" not in message, message
    assert str(tmp_path / "push_direction") in message and str(STUDIES_DIR / "push_direction.yaml") in message
    assert "closest of the 4 shipped studies: push_directions," in message
    assert study_file("push_directions") == STUDIES_DIR / "push_directions.yaml"


def test_axes_make_points_grid_zip_random_and_keys_hash_the_resolved_scenario(tmp_path):
    axes = "  - field: pushes[0].peak_N\n    range: {start: 5, stop: 15, num: 3}\n  - field: kernel.anchor\n    values: [planned, projected]\n"
    grid = expand(make_study(tmp_path, "g", axes))
    assert [p.values for p in grid] == [(5.0, "planned"), (5.0, "projected"), (10.0, "planned"),
                                        (10.0, "projected"), (15.0, "planned"), (15.0, "projected")]  # fmt: skip
    assert grid[2].overrides[-2:] == ("pushes[0].peak_N=10.0", "kernel.anchor=planned")
    # the same scenario, written otherwise (an int for a float), has the same key
    same = expand(make_study(tmp_path, "other", "  - field: pushes[0].peak_N\n    values: [10, 20]\n  - field: kernel.anchor\n    values: [planned]\n"))  # fmt: skip
    assert same[0].key == grid[2].key and len({p.key for p in grid}) == 6
    log = expand(make_study(tmp_path, "l", "  - field: servo.bandwidth_rad_per_s\n    logrange: {start: 10, stop: 1000, num: 3}\n"))  # fmt: skip
    np.testing.assert_allclose([p.values[0] for p in log], [10.0, 100.0, 1000.0])
    zipped = expand(make_study(tmp_path, "z", "  - field: pushes[0].peak_N\n    values: [1.0, 2.0]\n  - field: kernel.anchor\n    values: [planned, projected]\n", mode="zip"))  # fmt: skip
    assert [p.values for p in zipped] == [(1.0, "planned"), (2.0, "projected")]
    random_axes = "  - field: pushes[0].peak_N\n    range: {start: 5, stop: 15, num: 2}\n  - field: pushes[0].vector\n    directions: {count: 4}\n"
    draws = [expand(make_study(tmp_path, f"r{i}", random_axes, mode="random", extra="samples: 5\nseed: 3\n",
                               set_=[*SHORT, "pushes[0].direction=vector"])) for i in range(2)]  # fmt: skip
    assert [p.key for p in draws[0]] == [p.key for p in draws[1]] and len(draws[0]) == 5
    assert all(5 <= p.values[0] <= 15 and abs(np.linalg.norm(p.values[1]) - 1) < 1e-12 for p in draws[0])


def test_directions_are_unit_vectors_even_on_the_sphere():
    d = np.array(sphere_directions(200))
    np.testing.assert_allclose(np.linalg.norm(d, axis=1), 1.0, atol=1e-12)
    assert np.linalg.norm(d.mean(axis=0)) < 0.01, "not balanced"
    # equal areas: each of 8 octants holds about 1/8 of the points
    octants = np.unique(np.sign(d) @ [1, 2, 4], return_counts=True)[1]
    assert octants.min() >= 20 and octants.max() <= 30, octants


def test_status_of_a_stopped_run_says_its_criterion():
    assert status_of({"stats": {"stopped_early": None}}) == ("ok", "")
    blew = {"criterion": "blew_up", "reason": "at t = 0.1 s the simulation blew up", "at_s": 0.1, "began_s": 0.1}
    assert status_of({"stats": {"stopped_early": blew}}) == ("blew_up", blew["reason"])
    assert status_of({"stats": {"stopped_early": {**blew, "criterion": "drake_error"}}})[0] == "blew_up"
    assert status_of({"stats": {"stopped_early": {**blew, "criterion": "orientation_tolerance"}}}) == (
        "stopped",
        "orientation_tolerance",
    )


def _fails(scenario, *, logs):
    raise ZeroDivisionError("the evaluation divided by zero")


def test_an_exception_inside_a_point_is_an_error_row_with_its_last_line(tmp_path):
    from kernel_drake.studies.evaluations import SIMULATE, Evaluation, with_evaluations

    failing = with_evaluations(Evaluation("simulate", _fails, SIMULATE.headline_metrics))
    study = make_study(tmp_path, "e", "  - field: pushes[0].peak_N\n    values: [10.0]\n")
    (point,) = expand(study, failing)
    result = run_point(point.task)
    assert result["record"]["status"] == "error"
    assert result["record"]["reason"] == "ZeroDivisionError: the evaluation divided by zero"


# --------------------------------------------------------------------------------------------
# On Dask
# --------------------------------------------------------------------------------------------
def test_a_two_worker_study_records_every_status_and_writes_its_table(every_status):
    study, table, out = every_status
    assert list(table["status"]) == EXPECTED_STATUS, table[["status", "reason"]]
    assert table.loc[1, "reason"].endswith("pushes[0].peak_N: must not be negative, got -1.0")
    assert "bandwidth × period = 1.5 > 0.5" in table.loc[3, "reason"]
    assert table.loc[2, "reason"].startswith("at t = ") and "blew up" in table.loc[2, "reason"]
    assert table.loc[4, "reason"] == "orientation_tolerance"
    columns = [a.field for a in study.axes] + ["status", "reason", *study.metric_paths(), "wall_s", "key"]
    assert list(table.columns) == columns
    on_disk = pd.read_csv(out / "results.csv")
    assert list(on_disk.columns) == columns and list(on_disk["status"]) == EXPECTED_STATUS
    assert table.loc[0, "measured.orientation_error_rad.max"] > 0 and table.loc[0, "wall_s"] > 0
    assert len(point_files(out)) == 5
    record = json.loads((out / "points" / f"{table.loc[0, 'key']}.json").read_text())
    assert record["overrides"][-3:] == ["pushes[0].peak_N=10.0", "servo.bandwidth_rad_per_s=40.0",
                                        "stop.max_orientation_error_rad=0.0"]  # fmt: skip
    environment = json.loads((out / "study.json").read_text())["environment"]
    assert environment["cluster"]["workers"] == 2 and environment["versions"]["distributed"]
    assert list((out / "plots").glob("*.png")), "no plots"


def test_a_rerun_runs_only_the_missing_points(client, tmp_path):
    axes = "  - field: pushes[0].peak_N\n    values: [5.0, 10.0, 20.0]\n"
    first = run_study(make_study(tmp_path, "grow", axes), client=client, out_dir=tmp_path / "out", plots=False, **QUIET)
    assert (first.attrs["ran"], first.attrs["reused"]) == (3, 0)
    before = {p: p.stat().st_mtime_ns for p in (tmp_path / "out" / "points").iterdir()}
    more = make_study(tmp_path, "grow", "  - field: pushes[0].peak_N\n    values: [5.0, 10.0, 20.0, 30.0, 40.0]\n")
    second = run_study(more, client=client, out_dir=tmp_path / "out", plots=False, **QUIET)
    assert (second.attrs["ran"], second.attrs["reused"]) == (2, 3)
    assert all(p.stat().st_mtime_ns == t for p, t in before.items()), "a point on disk was run again"
    assert list(second["status"]) == ["ok"] * 5
    fresh = run_study(more, client=client, out_dir=tmp_path / "out", fresh=True, plots=False, **QUIET)
    assert fresh.attrs["ran"] == 5


def test_a_study_with_logs_keeps_each_point_s_logs(client, tmp_path):
    from kernel_drake.sim.results import Run

    study = make_study(tmp_path, "logs", "  - field: pushes[0].peak_N\n    values: [10.0]\n", extra="logs: true\n")
    table = run_study(study, client=client, out_dir=tmp_path / "out", plots=False, **QUIET)
    run = Run.load(tmp_path / "out" / "points" / f"{table.loc[0, 'key']}.npz")
    assert run.t_s[-1] == pytest.approx(0.4) and np.linalg.norm(run.push_W_N, axis=1).max() > 9.9
    again = run_study(study, client=client, out_dir=tmp_path / "out", plots=False, **QUIET)
    assert again.attrs["ran"] == 0


def test_point_files_are_the_same_bytes_alone_and_on_one_or_two_workers(every_status, tmp_path):
    study, _, two = every_status
    with cluster_client(workers=1, dashboard_address=LOOPBACK) as one_client:
        run_study(study, client=one_client, out_dir=tmp_path / "one", plots=False, **QUIET)
    alone = StudyStore(tmp_path / "alone").open()
    for point in reversed(expand(study)):  # another order, in this process
        alone.write_invalid(point, study.evaluate) if point.task is None else alone.write_point(run_point(point.task))
    files = point_files(two)
    assert len(files) == 5
    assert point_files(tmp_path / "one") == files
    assert point_files(tmp_path / "alone") == files


def test_start_sensitivity_through_the_study_gives_the_serial_numbers(client, tmp_path):
    from kernel_drake.experiments.starts import predicted, start_sensitivity
    from kernel_drake.kinematics.postures import paper_style_postures
    from kernel_drake.robot.arm import load_arm

    result = start_sensitivity(samples=6, seed=5, client=client, out_dir=tmp_path / "sens", log=lambda *_: None)
    arm, rows = load_arm(), []
    postures = paper_style_postures(arm, np.random.default_rng(5))
    while len(rows) < 6:  # the serial loop it replaces
        row = predicted(arm, next(postures))
        if row is not None:
            rows.append(row)
    for key, q in (("p5", 5), ("median", 50), ("p95", 95)):
        np.testing.assert_array_equal(result[key], np.percentile(np.array(rows), q, axis=0), err_msg=key)
    assert load_study(STUDIES_DIR / "start_sensitivity.yaml", STUDY_EVALUATIONS).axes[0].postures.count == 200


@pytest.mark.slow
def test_a_study_submitted_by_address_to_a_dask_scheduler_and_two_workers(dask_processes, tmp_path):
    from distributed import Client

    with Client(dask_processes, timeout="30s") as c:
        c.wait_for_workers(2, timeout=60)
    study = make_study(tmp_path, "remote", "  - field: pushes[0].peak_N\n    range: {start: 5, stop: 30, num: 6}\n")
    table = run_study(study, scheduler=dask_processes, out_dir=tmp_path / "out", plots=False, **QUIET)
    assert list(table["status"]) == ["ok"] * 6
    cluster = json.loads((tmp_path / "out" / "study.json").read_text())["environment"]["cluster"]
    assert cluster["scheduler"] == dask_processes and cluster["workers"] == 2 and not cluster["local"]
    workers = {json.loads(p.read_text())["worker"] for p in (tmp_path / "out" / "points").glob("*.time.json")}
    assert len(workers) == 2, workers


def _kill_workers_running(client, victims: dict, killed: list, stop: threading.Event) -> None:
    """Kill (SIGKILL) the worker process running each victim point, as many times as `victims` says."""
    seen = set()
    while not stop.is_set() and any(victims.values()):
        for address, keys in client.processing().items():
            for key in keys:
                name = key.removeprefix("point-")
                if victims.get(name) and (address, name) not in seen:
                    pid = client.run(os.getpid, workers=[address]).get(address)
                    if pid:
                        os.kill(pid, signal.SIGKILL)
                        seen.add((address, name))
                        victims[name] -= 1
                        killed.append((name, pid))
        time.sleep(0.01)


@pytest.mark.slow
def test_a_killed_worker_s_point_is_retried_once_on_another_then_recorded_as_error(tmp_path):
    axes = "  - field: pushes[0].peak_N\n    range: {start: 5, stop: 40, num: 8}\n"
    study = make_study(tmp_path, "kill", axes, set_=[*SHORT, "duration_s=1.0"])
    keys = [p.key for p in expand(study)]
    victims, killed, stop = {keys[1]: 1, keys[4]: 2}, [], threading.Event()
    with cluster_client(workers=2, dashboard_address=LOOPBACK) as c:
        killer = threading.Thread(target=_kill_workers_running, args=(c, victims, killed, stop), daemon=True)
        killer.start()
        try:
            table = run_study(study, client=c, out_dir=tmp_path / "out", plots=False, **QUIET)
        finally:
            stop.set()
            killer.join(timeout=10)
    assert len(killed) == 3, killed
    status = dict(zip(table["key"], table["status"]))
    assert len(status) == 8, "a point was lost"
    assert status.pop(keys[4]) == "error" and "worker died" in table.set_index("key").loc[keys[4], "reason"]
    assert set(status.values()) == {"ok"}, table[["status", "reason"]]
    retried = json.loads((tmp_path / "out" / "points" / f"{keys[1]}.time.json").read_text())["worker"]
    assert (keys[1], int(retried.rsplit(":", 1)[1])) not in killed, "the retried point ran on its killed worker"


@pytest.mark.slow
def test_ctrl_c_keeps_the_finished_points_and_a_rerun_runs_only_the_rest(tmp_path):
    path = tmp_path / "ctrl_c.yaml"
    path.write_text(study_text("ctrl_c", "  - field: pushes[0].peak_N\n    range: {start: 5, stop: 60, num: 12}\n",
                               set_=[*SHORT, "duration_s=1.0"]))  # fmt: skip
    out = tmp_path / "out"
    command = [*app_command("run_study"), str(path), "--workers", "2", "--out", str(out), "--no-plots"]  # fmt: skip
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)  # fmt: skip
    try:
        deadline = time.monotonic() + 90
        while len(point_files(out) if (out / "points").is_dir() else {}) < 2 and time.monotonic() < deadline:
            time.sleep(0.05)
        os.killpg(process.pid, signal.SIGINT)  # as Ctrl-C in a terminal: the whole process group
        stdout, stderr = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait(timeout=10)
    assert process.returncode == 130, (stdout, stderr)
    assert stderr.strip().splitlines() == [
        "kernel-drake study: interrupted (Ctrl-C): the points finished so far are kept; rerun to continue"
    ], stderr
    done = point_files(out)
    assert 2 <= len(done) < 12, len(done)
    before = {name: (out / "points" / name).stat().st_mtime_ns for name in done}
    rerun = subprocess.run(command, capture_output=True, text=True, timeout=120)
    assert rerun.returncode == 0, rerun.stderr
    assert f"12 points, {len(done)} on disk, {12 - len(done)} to run" in rerun.stdout
    assert len(point_files(out)) == 12
    assert all((out / "points" / name).stat().st_mtime_ns == t for name, t in before.items())
    assert list(pd.read_csv(out / "results.csv")["status"]) == ["ok"] * 12


def test_the_command_refuses_a_bad_study_with_one_line(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text(study_text("bad", "  - field: pushes[0].peak_N\n    valeus: [1.0]\n"))
    result = subprocess.run([*app_command("run_study"), str(path), "--out", str(tmp_path / "o")],
                            capture_output=True, text=True, timeout=120)  # fmt: skip
    assert result.returncode == 2, result.stderr
    assert result.stderr.count("\n") == 1 and "axes[0].valeus: unknown field (did you mean 'values'?)" in result.stderr
    assert not (tmp_path / "o").exists()


def test_the_shipped_studies_load_and_resolve(tmp_path):
    for path in sorted(STUDIES_DIR.glob("*.yaml")):
        study = load_study(path, STUDY_EVALUATIONS)
        assert study.name == path.stem
        if study.axes[0].postures is None:
            points = expand(study, STUDY_EVALUATIONS)
            assert points and all(p.task is not None for p in points), path.name
            assert len({p.key for p in points}) == len(points)


def test_with_json_the_study_prints_its_json_alone_on_stdout(tmp_path):
    """The study's lines and its runner's progress go to stderr; stdout parses as the summary."""
    study = tmp_path / "tiny.yaml"
    study.write_text(f"name: tiny\nbase: {BASE}\nset: [duration_s=0.2, log_period_s=0.01]\n"
                     "axes:\n  - field: pushes[0].peak_N\n    values: [5.0, 6.0]\n")  # fmt: skip
    result = helpers.run_script("run_study", study, "--out", tmp_path / "out", "--workers", "1", "--json",
                                "--no-plots", timeout=300)  # fmt: skip
    assert result.returncode == 0, result.stderr[-2000:]
    summary = json.loads(result.stdout)
    assert summary["ran"] == 2 and summary["status_counts"]["ok"] == 2
    assert "tiny: 2/2 points (100 %)" in result.stderr
