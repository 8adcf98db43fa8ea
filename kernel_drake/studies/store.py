"""Where a study's results live (`out/studies/<name>/` by default), written as they come.

* `points/<key>.json`: one finished point (`kernel_drake.studies.points.record`: its overrides,
  status, reason and summary, every metric in it), written at once and atomically
  (`kernel_drake.outputs.write_json`), the same bytes wherever and in whatever order it ran;
  beside it `points/<key>.time.json` (its wall time in s and the worker, host:pid, that ran it:
  what differs from run to run) and, for a study with `logs: true`, `points/<key>.npz` (its logs).
  The timing and the logs are written before the point file, so a point file on disk is a point
  done: a rerun does not run it again (`StudyStore.done`). Read back, they are untrusted input
  (`kernel_drake.readback`: a regular file, bounded, checked against what wrote it:
  `kernel_drake.studies.points.check_record`, `check_timing`); a point whose files fail the check is
  not done: the rerun runs it again (`StudyStore.rejected` says why), and one whose file is no
  regular file at all (a FIFO, a link) is refused before anything runs.
* `results.csv`: one row per point of the study, in its order: one column per axis (named by its
  field path; a list value as JSON), `status`, `reason`, one column per metric (a list as JSON),
  `wall_s`, `key` (its point file).
* `study.json`: the study file (its fields and text), the base scenario's text, the environment
  (versions, host, CPUs, the cluster) and the counts of the last run.

The directory may be absent, empty, or one a study wrote (it holds `MARKER`, a regular file, and
points/ is a directory, neither a link), or a command's output directory (`kernel_drake.outputs`:
its marker; `force-envelope` keeps its trials in one); anything else is refused with an `OutputError` before
anything is written (exit code 4).
"""

from __future__ import annotations

import dataclasses
import importlib.metadata
import json
import os
import platform
import socket
import stat
import time
from pathlib import Path

import pandas as pd

from kernel_drake.config import ConfigError, read_text
from kernel_drake.outputs import MARKER as OUTPUTS_MARKER
from kernel_drake.outputs import OutputError, write_file, write_json, write_npz
from kernel_drake.readback import ReadBackError, read_json, read_npz
from kernel_drake.studies.points import Point, check_record, check_timing, metric, record
from kernel_drake.studies.spec import STATUSES, Study

MARKER = ".kernel_drake_study"
PACKAGES = ("kernel_drake", "drake", "dask", "distributed", "numpy", "pandas")
MAX_TIMING_BYTES = 10_000  # {"wall_s": ..., "worker": "host:pid"}


def _kind(path: Path) -> str | None:
    """None for a regular file or nothing at all; else what is there instead."""
    try:
        mode = path.lstat().st_mode
    except FileNotFoundError:
        return None
    if stat.S_ISREG(mode):
        return None
    return "a symbolic link" if stat.S_ISLNK(mode) else "not a regular file"


def _cell(value):
    """A table cell: lists and mappings as JSON, everything else as it is."""
    return json.dumps(value) if isinstance(value, (list, tuple, dict)) else value


class StudyStore:
    """The files of one study's output directory (module docstring)."""

    def __init__(self, directory):
        self.directory = Path(directory).absolute()
        self.points = self.directory / "points"
        self.rejected: dict[str, ReadBackError] = {}  # key: why its files on disk were not used

    def check(self) -> StudyStore:
        """Refuse (OutputError) a directory that is not a study's; writes nothing; returns self."""
        d = self.directory
        if d.is_symlink() or (d.exists() and not d.is_dir()):
            raise OutputError(f"{d}: exists and is not a directory; give a directory for the study")
        if not d.is_dir() or not any(d.iterdir()):
            return self
        markers = [d / m for m in (MARKER, OUTPUTS_MARKER) if (d / m).exists() or (d / m).is_symlink()]
        if not markers:
            raise OutputError(f"{d}: a directory no study wrote (no {MARKER}); give a new or empty one")
        for marker in markers:
            if _kind(marker):
                raise OutputError(f"{marker}: is {_kind(marker)}, not the marker kernel_drake writes; remove it")
        if self.points.is_symlink() or (self.points.exists() and not self.points.is_dir()):
            raise OutputError(f"{self.points}: is not a directory (a link, a file); remove it")
        return self

    def open(self) -> StudyStore:
        """Check the directory is ours (or new) and create it; returns self."""
        d = self.check().directory
        try:
            self.points.mkdir(parents=True, exist_ok=True)
        except OSError as error:
            raise OutputError(f"{d}: cannot write here: {error.strerror or error}") from None
        if not (d / MARKER).is_file():  # written once, atomically, never through a link (`write_file`)
            write_file(
                d / MARKER, lambda p: p.write_text("a kernel_drake study: points/ are kept and reused by a rerun\n")
            )
        return self

    def path(self, key: str, suffix: str = ".json") -> Path:
        """The file of point `key` in points/, with `suffix`."""
        return self.points / f"{key}{suffix}"

    def check_replaceable(self, key: str) -> None:
        """Refuse (OutputError) a point whose files are there but not regular files (a FIFO, a link):
        writing the point would replace what a study did not write."""
        for suffix in (".json", ".time.json", ".npz"):
            if _kind(self.path(key, suffix)) is not None:
                path = self.path(key, suffix)
                raise OutputError(
                    f"{path}: is {_kind(path)}, not a file a study writes; remove it, or give a new directory"
                )

    def done(self, key: str, *, logs: bool = False) -> bool:
        """Whether a point is on disk, as written (with its logs, if they are asked for and it ran)."""
        found = self.read(key)
        if found is None or not logs or found[0]["summary"] is None:  # no summary: no logs to keep
            return found is not None
        npz = self.path(key, ".npz")
        if _kind(npz) is not None:
            self.rejected[key] = ReadBackError(npz, f"is {_kind(npz)}", regular=False)
            return False
        return npz.exists()

    def write_point(self, result: dict) -> None:
        """One point's result (`kernel_drake.studies.points.run_point`): its logs and timing, then its file."""
        key = result["record"]["key"]
        if result.get("arrays") is not None:
            write_npz(self.path(key, ".npz"), result["arrays"])
        write_json(self.path(key, ".time.json"), result["timing"])
        write_json(self.path(key), result["record"])

    def write_invalid(self, point: Point, evaluate: str) -> None:
        """A point whose scenario is invalid: its file, with the reason, and no run."""
        result = {"record": record(point.key, evaluate, point.overrides, "invalid", point.reason, None)}
        self.write_point({**result, "timing": {"wall_s": 0.0, "worker": None}})

    def read(self, key: str) -> tuple[dict, dict] | None:
        """(point file, timing) of a point on disk, both as written; None if there is no point file,
        or if they are not as written (then `rejected[key]` says why)."""
        self.rejected.pop(key, None)
        path = self.path(key)
        if not path.exists() and not path.is_symlink():
            return None
        try:
            data = read_json(path, lambda value: check_record(value, key))
            timing = read_json(self.path(key, ".time.json"), check_timing, max_bytes=MAX_TIMING_BYTES)
        except ReadBackError as error:
            self.rejected[key] = error
            return None
        return data, timing

    def logs(self, key: str) -> dict:
        """The logs of a point on disk ({name: array}), read back bounded (ReadBackError if they are not as written)."""
        return read_npz(self.path(key, ".npz"))

    def table(self, study: Study, points: list[Point]) -> pd.DataFrame:
        """The results table of the study's points on disk (a point not on disk has no row)."""
        metrics = study.metric_paths()
        rows = []
        for point in points:
            found = self.read(point.key)
            if found is None:
                continue
            data, timing = found
            row = {axis.field: _cell(value) for axis, value in zip(study.axes, point.values)}
            row.update(status=data["status"], reason=data["reason"])
            row.update({m: _cell(metric(data["summary"], m)) for m in metrics})
            rows.append({**row, "wall_s": timing.get("wall_s"), "key": point.key})
        columns = [a.field for a in study.axes] + ["status", "reason", *metrics, "wall_s", "key"]
        return pd.DataFrame(rows, columns=columns)

    def write_table(self, table: pd.DataFrame) -> Path:
        """results.csv, atomically."""
        return write_file(self.directory / "results.csv", lambda p: table.to_csv(p, index=False))

    def write_study(self, study: Study, *, cluster: dict, counts: dict) -> Path:
        """study.json: the study, its files' text, the environment and `counts` (points by status, run, reused)."""
        fields = dataclasses.asdict(study)
        texts = {name: _text(path) for name, path in (("study", study.path), ("base", study.base_path))}
        return write_json(self.directory / "study.json", {"study": fields, "files": texts, "counts": counts,
                                                           "environment": environment(cluster)})  # fmt: skip


def _text(path) -> str | None:
    """The text of a study's file for study.json (bounded, as it was read), or None if it cannot be read now."""
    try:
        return read_text(path)
    except ConfigError:
        return None


def environment(cluster: dict) -> dict:
    """Where the study ran: versions, host, CPUs, the date, and `cluster` (scheduler, workers)."""
    versions = {}
    for name in PACKAGES:
        try:
            versions[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            versions[name] = None
    return {
        "date": time.strftime("%Y-%m-%d %H:%M:%S %z"),
        "host": socket.gethostname(),
        "python": platform.python_version(),
        "platform": platform.platform(),
        "cpus": os.cpu_count(),
        "versions": versions,
        "cluster": cluster,
    }


def status_counts(table: pd.DataFrame) -> dict:
    """{status: number of rows} over STATUSES (zeros included)."""
    counts = table["status"].value_counts().to_dict() if len(table) else {}
    return {status: int(counts.get(status, 0)) for status in STATUSES}


def ran_sentence(total: int, ran: int, reused: int, what: str = "trials") -> str:
    """How many of `total` ran and how many came from disk, saying only what is true: "60 trials ran",
    "60 trials, all reused from disk", "60 trials (40 ran, 20 reused from disk)"; the rest (a scenario
    that two of them share) "the same scenario as another"."""
    shared = total - ran - reused
    if ran == total:
        return f"{total} {what} ran"
    if reused == total:
        return f"{total} {what}, all reused from disk"
    parts = [f"{ran} ran"] * bool(ran) + [f"{reused} reused from disk"] * bool(reused)
    parts += [f"{shared} the same scenario as another"] * bool(shared)
    return f"{total} {what} ({', '.join(parts)})"
