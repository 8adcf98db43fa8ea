"""The points of a study (`kernel_drake.studies.spec`) and the evaluation of one point.

* `expand(study)`: one `Point` per combination of the axes' values (grid: their product; zip: side
  by side; random: `samples` seeded draws — uniform in a range, log-uniform in a logrange, uniform
  on the sphere, one of the values otherwise), in the study's order. A point is the base scenario
  with ``PATH=VALUE`` overrides (`kernel_drake.sim.overrides`: the study's `set`, then one per axis),
  resolved and validated here; its key is the hash of the evaluation and the fully resolved
  scenario (`point_key`: `kernel_drake.sim.scenario.as_dict`, JSON with sorted keys), so the same
  scenario has the same key in any study. A point whose overrides make an invalid scenario has no
  task, only the reason.
* `run_point(task)`: evaluates one point — on a Dask worker or here — from what the task carries
  (the base file's text and path, the overrides, the evaluation): no global state. Its status:
  ok | invalid (a bad scenario: the exit-2 class) | blew_up (it blew up or Drake failed: the
  exit-3 class) | stopped (another criterion of the scenario's `stop` section ended it: the
  criterion is the reason) | error (an exception: its last line). Its record (the point file)
  holds no wall time (the timing goes beside it), so a point's file is the same bytes wherever
  and in whatever order it ran.
"""

import hashlib
import itertools
import json
import math
import os
import socket
import time
import traceback
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np
import yaml

from kernel_drake.config import ConfigError, InputError, attached, read_text
from kernel_drake.kinematics.postures import paper_style_postures, regular_postures
from kernel_drake.readback import check_fields
from kernel_drake.robot.arm import load_arm
from kernel_drake.sim.overrides import parse_path
from kernel_drake.sim.scenario import Scenario, ScenarioError, as_dict, loads_scenario, resolve_shared
from kernel_drake.studies.evaluations import EVALUATIONS, Evaluation
from kernel_drake.studies.spec import KEY_CHARS, MAX_POINTS, STATUSES, Axis, Postures, Study, StudyError, study_error
from kernel_drake.systems.watchdog import MAX_WALL_TIME_S


def sphere_directions(count: int) -> list[list[float]]:
    """`count` unit vectors evenly spread over the sphere (Fibonacci lattice: equal areas in z)."""
    i = np.arange(count) + 0.5
    z = 1.0 - 2.0 * i / count
    r, phi = np.sqrt(1.0 - z * z), i * math.pi * (3.0 - math.sqrt(5.0))
    return np.column_stack([r * np.cos(phi), r * np.sin(phi), z]).tolist()


def _postures(spec: Postures, base: Scenario, tick=None) -> list[list[float]]:
    """The axis's postures, `tick(found)` after each (a `Ticker`: progress once a second)."""
    arm = load_arm(**base.arm.model_arguments())
    tries = 1000 * spec.count
    if spec.kind == "regular":
        drawn = regular_postures(arm, spec.seed)
    else:
        drawn = paper_style_postures(arm, np.random.default_rng(spec.seed), tries=tries)
    found = []
    for q in itertools.islice(drawn, spec.count):
        found.append(q.tolist())
        if tick is not None:
            tick(len(found))
    if len(found) < spec.count:
        raise StudyError(f"postures: only {len(found)} of {tries:,} candidates are paper-style postures "
                         f"of {arm.model_path.name}, fewer than {spec.count}")  # fmt: skip
    return found


def axis_values(axis: Axis, base: Scenario, log=None, label: str = "study") -> list:
    """The values of an axis in grid and zip modes (JSON-able: floats, strings, lists); drawing
    postures, `log` (if given) gets a progress line each second while it takes longer than one."""
    if axis.values is not None:
        return list(axis.values)
    if axis.range is not None:
        return np.linspace(axis.range.start, axis.range.stop, axis.range.num).tolist()
    if axis.logrange is not None:
        return np.geomspace(axis.logrange.start, axis.logrange.stop, axis.logrange.num).tolist()
    if axis.directions is not None:
        return sphere_directions(axis.directions.count)
    return _postures(axis.postures, base, Ticker(f"{label}: drew", axis.postures.count, "postures", log))


def _draw(axis: Axis, rng: np.random.Generator, values: list | None):
    """One random-mode value: uniform in a range, log-uniform in a logrange, uniform on the sphere,
    else one of the axis's values."""
    if axis.range is not None:
        return float(rng.uniform(axis.range.start, axis.range.stop))
    if axis.logrange is not None:
        return float(math.exp(rng.uniform(math.log(axis.logrange.start), math.log(axis.logrange.stop))))
    if axis.directions is not None:
        v = rng.normal(size=3)
        return (v / np.linalg.norm(v)).tolist()
    return values[int(rng.integers(len(values)))]


def combinations(study: Study, base: Scenario, log=None) -> list[tuple]:
    """One tuple of axis values per point, in the study's order (`log`: as for `axis_values`)."""
    axes, label = study.axes, f"study {study.name}"
    if study.mode == "random":
        discrete = [axis_values(a, base, log, label) if a.values is not None or a.postures else None for a in axes]
        rng = np.random.default_rng(study.seed)
        return [tuple(_draw(a, rng, v) for a, v in zip(axes, discrete)) for _ in range(study.samples)]
    values = [axis_values(a, base, log, label) for a in axes]
    lengths = [len(v) for v in values]
    if study.mode == "zip":
        if len(set(lengths)) != 1:
            raise study_error("axes", f"zip mode needs axes of one length, got {lengths}")
        return list(zip(*values))
    if math.prod(lengths) > MAX_POINTS:
        raise study_error("axes", f"the grid has {math.prod(lengths):,} points, more than {MAX_POINTS:,}")
    return list(itertools.product(*values))


def yaml_value(value) -> str:
    """A value as the YAML of an override (flow style; floats exact, always with a dot: 1.0e-05)."""
    return yaml.safe_dump(value, default_flow_style=True, width=1_000_000_000).removesuffix("\n...\n").strip()


def point_key(scenario: Scenario, evaluate: str) -> str:
    """The key of a point: the hash of its evaluation and its fully resolved scenario."""
    text = json.dumps({"evaluate": evaluate, "scenario": as_dict(scenario)}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:KEY_CHARS]


@dataclass(frozen=True)
class PointTask:
    """Everything a worker needs to evaluate a point (no global state): the base file's text and
    path (its folder resolves relative model paths), the overrides, the evaluation, the key."""

    key: str
    base_text: str
    source: str
    overrides: tuple
    evaluate: str
    function: Callable[..., tuple[dict, dict | None]]  # the evaluation's (`Evaluation.function`)
    logs: bool = False
    wall_budget_s: float = MAX_WALL_TIME_S  # its scenario's stop.max_wall_time_s: a run ends within it


@dataclass(frozen=True)
class Point:
    """One point of a study: its axis values, its overrides, its key; `task` is None for a point
    whose scenario is invalid (then `reason` says why)."""

    values: tuple
    overrides: tuple
    key: str
    task: PointTask | None
    reason: str = ""


PROGRESS_EVERY_S = 1.0  # expanding a large study says how far it is, once a second


def expand(study: Study, evaluations: Mapping[str, Evaluation] = EVALUATIONS, *, log=None) -> list[Point]:
    """The points of the study, each resolved (and so validated) here, in the study's order;
    `evaluations` holds the study's `evaluate`. `log` (if given) gets a progress line each second
    while it takes longer than one."""
    evaluation = evaluations[study.evaluate]
    base_text = read_text(study.base_path, error=ScenarioError)
    with attached(study.path):
        return _points(study, evaluation, base_text, log)


class Ticker:
    """`tick(i)`: logs "<what> i of total <noun> in t s" (`log`, if not None), at most once per
    PROGRESS_EVERY_S and only once the work has taken longer than that: the progress of the work
    before a study's first point runs (drawing postures, resolving points)."""

    def __init__(self, what: str, total: int, noun: str, log):
        self.what, self.total, self.noun, self.log = what, total, noun, log
        self.start = self.shown = time.perf_counter()

    def __call__(self, i: int) -> None:
        """Count `i` done (of `total`); log a line if a second has passed since the last."""
        now = time.perf_counter()
        if self.log is not None and now - self.shown >= PROGRESS_EVERY_S:
            self.shown = now
            self.log(f"{self.what} {i:,} of {self.total:,} {self.noun} in {now - self.start:.0f} s")


def _points(study: Study, evaluation: Evaluation, base_text: str, log=None) -> list[Point]:
    try:  # the arm that postures are drawn for: the base's, as `set` may change it
        base = loads_scenario(base_text, source=study.base_path, overrides=study.set)
    except ConfigError:  # `set` may need the axes' values to be valid (direction: vector)
        base = loads_scenario(base_text, source=study.base_path)
    points, combos = [], combinations(study, base, log)
    tick = Ticker(f"study {study.name}: resolved", len(combos), "points", log)
    texts = {}  # the override of each axis value, written once: (axis, repr) -> text

    def override(i: int, axis: Axis, value) -> str:
        key = (i, repr(value))
        if key not in texts:
            texts[key] = f"{axis.field}={yaml_value(value)}"
        return texts[key]

    for i, combo in enumerate(combos):
        tick(i)
        overrides = (*study.set, *(override(j, a, v) for j, (a, v) in enumerate(zip(study.axes, combo))))
        try:
            scenario = resolve_shared(base_text, source=study.base_path, overrides=overrides)
        except ConfigError as error:
            blob = json.dumps({"evaluate": study.evaluate, "base": base_text, "overrides": overrides})
            key = hashlib.sha256(blob.encode()).hexdigest()[:KEY_CHARS]
            points.append(Point(combo, overrides, key, None, _one_line(error)))
            continue
        key = point_key(scenario, study.evaluate)
        task = PointTask(key, base_text, study.base_path, overrides, study.evaluate, evaluation.function, study.logs,
                         scenario.stop.max_wall_time_s)  # fmt: skip
        points.append(Point(combo, overrides, key, task))
    return points


def _one_line(error: BaseException) -> str:
    return " ".join(str(error).split())[:1000]


def last_line(error: BaseException) -> str:
    """The last line of an exception as Python prints it ("ValueError: ...")."""
    lines = "".join(traceback.format_exception_only(type(error), error)).strip().splitlines()
    return " ".join((lines[-1] if lines else type(error).__name__).split())[:1000]


def status_of(summary: dict) -> tuple[str, str]:
    """(status, reason) of an evaluated point: ok, blew_up (it blew up, Drake failed) or stopped
    (another `stop` criterion ended the run: the criterion is the reason)."""
    stop = summary.get("stats", {}).get("stopped_early")
    if not stop:
        return "ok", ""
    if stop["criterion"] in ("blew_up", "drake_error"):
        return "blew_up", stop["reason"]
    return "stopped", stop["criterion"]


def record(key: str, evaluate: str, overrides, status: str, reason: str, summary) -> dict:
    """The JSON of a point file (points/<key>.json): what it is, how it ended, its summary."""
    return {"key": key, "evaluate": evaluate, "overrides": list(overrides), "status": status, "reason": reason,
            "summary": summary}  # fmt: skip


RECORD_FIELDS = {"key": str, "evaluate": str, "overrides": list, "status": str, "reason": str,
                 "summary": (dict, type(None))}  # fmt: skip
TIMING_FIELDS = {"wall_s": (float, int, type(None)), "worker": (str, type(None))}
MAX_REASON_CHARS = 1000  # `_one_line` and `last_line` cut a reason there


def check_record(data, key: str) -> None:
    """`data` is a point file of point `key` as `record` writes it (TypeError/ValueError: why not)."""
    check_fields(data, RECORD_FIELDS, where="the point file")
    if data["key"] != key:
        raise ValueError(f"the point file holds key {data['key'][:40]!r}, not {key!r}")
    if data["status"] not in STATUSES:
        raise ValueError(f"status {data['status'][:40]!r} is none of {', '.join(STATUSES)}")
    if len(data["reason"]) > MAX_REASON_CHARS or "\n" in data["reason"]:
        raise ValueError(f"the reason is not one line of at most {MAX_REASON_CHARS} characters")
    if not all(isinstance(o, str) for o in data["overrides"]):
        raise TypeError("an override is not a string")
    if data["status"] in ("ok", "blew_up", "stopped"):
        _check_outcome(data)


STOP_FIELDS = {"at_s": (float, int), "began_s": (float, int), "criterion": str, "reason": str}


def _check_outcome(data: dict) -> None:
    """A run point's summary says how it ended, and its status and reason say the same."""
    summary = data["summary"]
    if summary is None:
        raise ValueError(f"a point of status {data['status']} has no summary")
    stats = summary.get("stats", {})
    if not isinstance(stats, dict):
        raise TypeError("the summary's stats are not a mapping")
    if stats.get("stopped_early"):
        check_fields(stats["stopped_early"], STOP_FIELDS, where="stats.stopped_early")
    if status_of(summary) != (data["status"], data["reason"]):
        raise ValueError(f"status {data['status']} is not what its summary says ({status_of(summary)[0]})")


def check_timing(data) -> None:
    """`data` is a point's timing file as `run_point` writes it (TypeError/ValueError: why not)."""
    check_fields(data, TIMING_FIELDS, where="the timing file")
    if data["wall_s"] is not None and data["wall_s"] < 0:
        raise ValueError("wall_s is negative")


def run_point(task: PointTask) -> dict:
    """Evaluate one point: {"record": its point file's JSON, "arrays": its logs or None,
    "timing": {"wall_s": wall time here (s), "worker": host:pid}}. Never raises for a bad point."""
    start = time.perf_counter()
    summary = arrays = None
    try:
        scenario = loads_scenario(task.base_text, source=task.source, overrides=task.overrides)
        if point_key(scenario, task.evaluate) != task.key:
            raise RuntimeError("this worker resolves the point to another scenario (another kernel_drake version?)")
        summary, arrays = task.function(scenario, logs=task.logs)
        status, reason = status_of(summary)
    except InputError as error:
        status, reason = "invalid", _one_line(error)
    except Exception as error:
        status, reason = "error", last_line(error)
    return point_result(task, status, reason, summary, arrays, start_s=start)


def point_result(task: PointTask, status: str, reason: str, summary, arrays, *, start_s: float) -> dict:
    """`task`'s result as `run_point` gives it, its wall time since `start_s` (`time.perf_counter`)."""
    timing = {"wall_s": time.perf_counter() - start_s, "worker": f"{socket.gethostname()}:{os.getpid()}"}
    return {"record": record(task.key, task.evaluate, task.overrides, status, reason, summary), "arrays": arrays,
            "timing": timing}  # fmt: skip


def metric(summary, path: str):
    """The value at a summary path (``measured.orientation_error_rad.max``, ``a.b[1]``), or None."""
    node = summary
    for step in parse_path(path):
        inside = isinstance(node, list) and step < len(node) if isinstance(step, int) else isinstance(node, dict)
        if not inside or (isinstance(step, str) and step not in node):
            return None
        node = node[step]
    return node
