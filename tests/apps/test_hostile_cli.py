"""Hostile command lines, output paths, signals and API calls: each ends in exit 0 with finite
results, or exit 2 (bad input), 3 (stopped early, outputs written) or 4 (an output that cannot be
written), 130/143 (interrupted), with exactly one stderr line; nothing half-written; no
non-regular file replaced; the previous outputs kept whenever a run does not finish."""

import contextlib
import errno
import io
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from kernel_drake import outputs
from kernel_drake.apps import record, reproduce_paper, run_scenario
from kernel_drake.apps.cli import EXIT_OUTPUT_FAILED
from kernel_drake.apps.launch import INTERRUPTED
from kernel_drake.sim.builder import build_diagram, simulate
from kernel_drake.sim.scenario import Scenario, ScenarioError
from kernel_drake.systems.pushes import PushConfig

from helpers import app_command, memory_budget, working_directory

SHORT = "duration_s: 0.05\nlog_period_s: 0.01\npushes: [{start_s: 0.0, rise_s: 0.02, hold_s: 0.02}]\n"
MAX_LINE_CHARS = 500


def call(main, argv):
    """(exit code, stdout, stderr) of a script's main(argv), in this process, in a 2 GiB budget."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), memory_budget():
        try:
            code = main(argv)
        except SystemExit as exit_:  # argparse's --help and errors
            code = exit_.code
    return code, out.getvalue(), err.getvalue()


def assert_one_line(code, stderr, allowed=(0, 2, 3, 4)):
    assert code in allowed, (code, stderr)
    assert "Traceback" not in stderr, stderr
    if code != 0:
        lines = stderr.strip().splitlines()
        assert len(lines) == 1, stderr
        assert len(lines[0]) <= MAX_LINE_CHARS, f"{len(lines[0])} characters: {lines[0][:200]}"


def no_temporaries(folder: Path, pid: int | None = None):
    """No hidden temporary file or staging directory in `folder` (of process `pid`, if given: a
    SIGKILLed run may leave its own, which the next run removes)."""
    leftovers = [p.name for p in folder.iterdir() if p.name.startswith(".") and p.name != outputs.MARKER]
    if pid is not None:
        leftovers = [name for name in leftovers if f"{outputs._STAGING}{pid}-" in name]
    assert not leftovers, leftovers


@pytest.fixture
def scenario_file(tmp_path):
    path = tmp_path / "short.yaml"
    path.write_text(SHORT)
    return path


@pytest.fixture
def previous(tmp_path, scenario_file):
    """An output directory from an earlier, complete run."""
    out = tmp_path / "out"
    code, _, err = call(run_scenario.main, [str(scenario_file), "--out", str(out)])
    assert code == 0, err
    return out, {p.name: p.read_bytes() for p in out.iterdir()}


# -- output paths -----------------------------------------------------------------------------


def test_out_that_is_a_file_a_path_under_a_file_or_a_device_is_refused_and_left_alone(tmp_path, scenario_file):
    a_file = tmp_path / "taken.txt"
    a_file.write_text("mine")
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    for target in (a_file, a_file / "sub", Path("/dev/null"), fifo):
        code, _, err = call(run_scenario.main, [str(scenario_file), "--out", str(target)])
        assert_one_line(code, err)
        assert code == EXIT_OUTPUT_FAILED and str(target) in err, err
    assert a_file.read_text() == "mine" and Path("/dev/null").is_char_device() and fifo.is_fifo()
    no_temporaries(tmp_path)


def test_a_directory_we_did_not_write_is_never_replaced(tmp_path, scenario_file):
    home = tmp_path / "home"
    home.mkdir()
    (home / "thesis.tex").write_text("years of work")
    code, _, err = call(run_scenario.main, [str(scenario_file), "--out", str(home)])
    assert_one_line(code, err)
    assert code == EXIT_OUTPUT_FAILED and "did not write" in err
    assert [p.name for p in home.iterdir()] == ["thesis.tex"]


def test_record_never_replaces_a_fifo_a_device_or_a_directory(tmp_path, scenario_file):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    folder = tmp_path / "folder"
    (folder / f"{scenario_file.stem}.html").mkdir(parents=True)  # where the recording would go
    for target in (fifo, Path("/dev/null"), folder):
        code, _, err = call(record.main, [str(scenario_file), "--out", str(target)])
        assert_one_line(code, err)
        assert code == EXIT_OUTPUT_FAILED, err
    assert fifo.is_fifo() and Path("/dev/null").is_char_device()
    assert [p.name for p in folder.iterdir()] == [f"{scenario_file.stem}.html"]
    assert not any((folder / f"{scenario_file.stem}.html").iterdir())


def test_record_out_is_a_folder_and_the_file_form_is_one_line(tmp_path, scenario_file):
    code, _, err = call(record.main, [str(scenario_file), "--out", str(tmp_path / "x.html")])
    assert_one_line(code, err)
    assert code == 2 and "--out" in err and "a folder" in err and not (tmp_path / "x.html").exists()


@pytest.mark.parametrize("fault", [errno.ENOSPC, errno.EROFS, errno.EACCES])
def test_a_failing_write_keeps_the_previous_outputs_whole(monkeypatch, tmp_path, scenario_file, previous, fault):
    """A full or read-only file system, emulated (CI runs as root, which no permission stops)."""
    out, before = previous
    real = outputs.write_file
    calls = []

    def failing(path, write):
        calls.append(path)
        if len(calls) == 2:  # the summary, after the logs were written
            raise outputs.OutputError(f"{path}: cannot write: {os.strerror(fault)}")
        return real(path, write)

    monkeypatch.setattr(run_scenario, "write_json", lambda path, obj: failing(path, lambda p: p.write_text("{}")))
    monkeypatch.setattr(run_scenario, "write_npz", lambda path, run: failing(path, lambda p: p.write_bytes(b"x")))
    code, _, err = call(run_scenario.main, [str(scenario_file), "--out", str(out)])
    assert_one_line(code, err)
    assert code == EXIT_OUTPUT_FAILED and os.strerror(fault) in err
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before, "the previous outputs, untouched"
    no_temporaries(out.parent)


def test_an_os_error_inside_the_transaction_is_one_line_and_leaves_nothing(tmp_path):
    target = tmp_path / "out"
    with pytest.raises(outputs.OutputError, match="No space left"), outputs.OutputDirectory(target) as staging:
        (staging / "half.npz").write_bytes(b"half")
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
    assert not target.exists()
    no_temporaries(tmp_path)


def test_carried_files_start_in_the_staging_directory_as_links_never_links_fifos_or_changes(tmp_path):
    """`OutputDirectory(carry=...)`: the previous outputs' regular files under a carried folder start
    in the staging directory (a rerun reuses them); a symbolic link or a FIFO there is left behind; what
    the run writes replaces its own name, never the previous file; a failed run changes nothing."""
    target, users = tmp_path / "out", tmp_path / "users.txt"
    users.write_text("a user's file\n")
    with outputs.OutputDirectory(target) as staging:
        (staging / "studies" / "a" / "points").mkdir(parents=True)
        (staging / "studies" / "a" / "points" / "k.json").write_text("{}\n")
        (staging / "summary.md").write_text("old\n")
    points = target / "studies" / "a" / "points"
    os.symlink(users, points / "link.json")
    os.mkfifo(points / "fifo.json")
    os.symlink(tmp_path, target / "studies" / "elsewhere")
    with pytest.raises(RuntimeError), outputs.OutputDirectory(target, carry=["studies"]) as staging:
        outputs.write_file(staging / "studies" / "a" / "points" / "k.json", lambda p: p.write_text("new\n"))
        raise RuntimeError("the run fails")
    assert (points / "k.json").read_text() == "{}\n" and (target / "summary.md").read_text() == "old\n"
    with outputs.OutputDirectory(target, carry=["studies"]) as staging:
        carried = sorted(p.name for p in (staging / "studies" / "a" / "points").iterdir())
        assert carried == ["k.json"] and not (staging / "studies" / "elsewhere").exists(), carried
        assert not (staging / "summary.md").exists()  # only the carried folder
        before = (points / "k.json").read_text()
        outputs.write_file(staging / "studies" / "a" / "points" / "k.json", lambda p: p.write_text("new\n"))
        assert (points / "k.json").read_text() == before  # the previous file is not written through the link
    assert (target / "studies" / "a" / "points" / "k.json").read_text() == "new\n"
    assert users.read_text() == "a user's file\n" and sorted(p.name for p in tmp_path.iterdir()) == ["out", "users.txt"]


def test_a_killed_run_leaves_a_staging_directory_that_the_next_run_removes(tmp_path, scenario_file, previous):
    out, before = previous
    stale = tmp_path / f".out{outputs._STAGING}999999999-abc"
    stale.mkdir()
    (stale / outputs.MARKER).write_text("")
    code, _, err = call(run_scenario.main, [str(scenario_file), "--out", str(out)])
    assert code == 0, err
    assert not stale.exists() and set(before) == {p.name for p in out.iterdir()}


# -- runs that lose the arm, and JSON -----------------------------------------------------------


def test_a_push_the_arm_cannot_hold_stops_the_run_with_exit_3_and_its_outputs(tmp_path):
    path = tmp_path / "flung.yaml"
    path.write_text("duration_s: 1.0\npushes: [{direction: left, peak_N: 10000.0, start_s: 0.0}]\n")
    out = tmp_path / "out"
    code, _, err = call(run_scenario.main, [str(path), "--out", str(out)])
    assert_one_line(code, err)
    assert code == 3 and ("velocity limit" in err or "position range" in err), err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["stats"]["stopped_early"]["criterion"] in ("velocity_limit", "joint_range")
    assert summary["duration_s"] < 1.0


def test_a_stated_pose_tolerance_stops_the_run(tmp_path):
    path = tmp_path / "tolerance.yaml"
    path.write_text("duration_s: 1.0\nstop: {max_orientation_error_rad: 0.01}\n")  # the drift crosses it
    code, _, err = call(run_scenario.main, [str(path), "--out", str(tmp_path / "out")])
    assert code == 3 and "stop.max_orientation_error_rad" in err, err


def test_record_of_a_run_that_stops_early_exits_3(tmp_path):
    path = tmp_path / "unstable.yaml"
    path.write_text("duration_s: 0.5\nservo: {period_s: 0.0, bandwidth_rad_per_s: 5000.0}\n")
    code, _, err = call(record.main, [str(path), "--out", str(tmp_path / "recordings")])
    assert_one_line(code, err)
    assert code == 3 and (tmp_path / "recordings" / "unstable.html").is_file()


def test_no_json_file_holds_nan_or_infinity(tmp_path):
    path = outputs.write_json(tmp_path / "x.json", {"a": math.nan, "b": [math.inf, -math.inf, 1.5], "c": {"d": 2}})
    assert json.loads(path.read_text()) == {"a": None, "b": [None, None, 1.5], "c": {"d": 2}}


# -- bounded work -----------------------------------------------------------------------------


@pytest.mark.parametrize("duration", ["inf", "1e9", "-1", "nan", "soon", "0"])
def test_reproduce_paper_bounds_its_duration(duration, tmp_path):
    code, _, err = call(reproduce_paper.main, ["--duration", duration, "--out", str(tmp_path / "p")])
    assert_one_line(code, err)
    assert code == 2 and not (tmp_path / "p").exists(), err


@pytest.mark.parametrize(
    "text, field",
    [
        ("duration_s: 10.0\nsimulator: {max_step_size: 1.0e-6}", "simulator.max_step_size"),
        ("duration_s: 100.0\nsimulator: {target_realtime_rate: 0.1}", "simulator.target_realtime_rate"),
        ("duration_s: 1.0e6", "period_s"),
        ("stop: {max_wall_time_s: 1.0e6}", "stop.max_wall_time_s"),
        ("pushes: [" + ", ".join(["{}"] * 101) + "]", "pushes"),
        ("arm: {q0_rad: [" + ", ".join(["0"] * 1001) + "]}", "arm.q0_rad"),
    ],
)
def test_a_scenario_cannot_ask_for_unbounded_work(tmp_path, text, field):
    path = tmp_path / "big.yaml"
    path.write_text(text)
    code, _, err = call(run_scenario.main, [str(path), "--out", str(tmp_path / "out")])
    assert_one_line(code, err)
    assert code == 2 and field in err, err


# -- the Python API validates as the command does -------------------------------------------------


@pytest.mark.parametrize(
    "change, field",
    [
        (lambda s: setattr(s.kernel, "anchor", "projectd"), "kernel.anchor"),
        (lambda s: setattr(s, "duration_s", -1.0), "duration_s"),
        (lambda s: setattr(s, "pushes", [PushConfig(direction="vektor")]), "pushes[0].direction"),
        (lambda s: setattr(s.servo, "bandwidth_rad_per_s", math.nan), "servo.bandwidth_rad_per_s"),
    ],
)
def test_simulate_and_build_diagram_raise_our_typed_error_never_system_exit(change, field):
    scenario = Scenario()
    change(scenario)
    for call_ in (simulate, build_diagram):
        with pytest.raises(ScenarioError, match=field.replace("[", r"\[").replace(".", r"\.")):
            call_(scenario)


# -- hostile command lines ----------------------------------------------------------------------

values = st.one_of(
    st.sampled_from(["", "-1", "0", "nan", "inf", "1e308", "0.02", "abc", "--", "-", "/dev/null", "\x7f", "ⅹ" * 50]),
    st.text(max_size=30),
)
flags = st.sampled_from(["--out", "--duration", "--graphviz", "--no-record", "--bogus", "-h", "--help", "--quick"])


@settings(max_examples=150, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(st.sampled_from(["run_scenario", "record", "reproduce_paper"]), st.lists(st.one_of(flags, values), max_size=5))
def test_hostile_command_lines(tmp_path_factory, script, argv):
    folder = tmp_path_factory.mktemp("argv")
    main = {"run_scenario": run_scenario.main, "record": record.main, "reproduce_paper": reproduce_paper.main}[script]
    # Never a real reproduction of 3 s experiments here: keep each case short.
    if script == "reproduce_paper" and "--duration" not in argv and not {"-h", "--help"} & set(argv):
        argv = [*argv, "--duration", "0.02", "--no-record"]
    with working_directory(folder):
        code, _, err = call(main, argv)
    assert_one_line(code, err)


# -- signals --------------------------------------------------------------------------------------


def start_reproduction(out: Path):
    command = [*app_command("reproduce_paper"), "--out", str(out), "--no-record"]
    return subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


@pytest.fixture(scope="module")
def first_reproduction(tmp_path_factory):
    out = tmp_path_factory.mktemp("signals") / "paper"
    process = start_reproduction(out)
    assert process.wait(timeout=300) == 0, process.stderr.read()
    return out


def children(pid: int) -> set[int]:
    """The processes `pid` started and that still run (its LocalCluster's workers among them)."""
    found = set()
    for task in Path(f"/proc/{pid}/task").glob("*"):
        with contextlib.suppress(OSError):
            found |= {int(child) for child in (task / "children").read_text().split()}
    return found


def running(pid: int) -> bool:
    """Whether process `pid` exists and is no zombie (an orphan's zombie waits for a reaper)."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def snapshot(out: Path) -> set:
    return {str(p.relative_to(out)) for p in out.rglob("*") if p.is_file()}


# Moments: while the experiments simulate on the cluster, while the figures and files are written,
# and around the commit at the end.
MOMENTS = {"simulating": ("reproduce: 5 scenarios on", 0.5), "writing": ("paper_push_left: simulated", 0.2),
           "committing": ("paper_push_left: simulated", 1.0)}  # fmt: skip


@pytest.mark.slow
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM, signal.SIGKILL])
@pytest.mark.parametrize("moment", sorted(MOMENTS))
def test_a_signal_at_any_moment_leaves_the_previous_or_the_complete_new_outputs(first_reproduction, signum, moment):
    out = first_reproduction
    before = snapshot(out)
    process = start_reproduction(out)
    marker, delay_s = MOMENTS[moment]
    for line in process.stdout:
        if line.startswith(marker):
            break
    time.sleep(delay_s)
    workers = children(process.pid)
    process.send_signal(signum)
    code = process.wait(timeout=300)
    stderr = process.stderr.read()
    deadline = time.monotonic() + 20
    while any(map(running, workers)) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not any(map(running, workers)), "a process the command started outlives it"
    summary = json.loads((out / "summary.json").read_text())
    assert snapshot(out) == before and summary["files"]["figures"], "the previous or the complete new outputs"
    if code == 0:
        return  # the signal came after the run had finished
    assert "Traceback" not in stderr, stderr
    if signum != signal.SIGKILL:
        assert code == 128 + signum, (code, stderr)
        assert len(stderr.strip().splitlines()) == 1, stderr
        no_temporaries(out.parent, process.pid)


def _maps_drake(pid: int) -> bool:
    """Whether process `pid` has loaded libdrake (it is importing pydrake, or past it)."""
    try:
        return "libdrake" in Path(f"/proc/{pid}/maps").read_text()
    except OSError:
        return False


@pytest.mark.parametrize("command", ["python -m kernel_drake", "kernel-drake"])
def test_ctrl_c_while_pydrake_imports_is_one_line_and_exit_130(tmp_path, command):
    if not Path(f"/proc/{os.getpid()}/maps").is_file():
        pytest.skip("needs /proc to see when the process imports pydrake")
    argv = {"python -m kernel_drake": app_command("run_scenario"),
            "kernel-drake": [str(Path(sys.executable).parent / "kernel-drake"), "run"]}[command]  # fmt: skip
    out = tmp_path / "out"
    process = subprocess.Popen([*argv, "paper_frontal_push", "--out", str(out)], stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True)  # fmt: skip
    deadline = time.monotonic() + 60
    while not _maps_drake(process.pid) and process.poll() is None and time.monotonic() < deadline:
        time.sleep(0.002)
    process.send_signal(signal.SIGINT)  # pydrake's shared library is loaded, its modules still import
    _, stderr = process.communicate(timeout=120)
    assert process.returncode == 130 and "Traceback" not in stderr, (process.returncode, stderr)
    assert stderr.strip().splitlines() == [f"kernel-drake run: {INTERRUPTED}"], stderr
    assert not out.exists()
