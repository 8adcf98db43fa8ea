"""Running a study's points on Dask (`dask.distributed`): on this machine or on a cluster, the same code.

* `cluster_client(workers=, scheduler=)`: a `distributed.Client` on a new `LocalCluster` (worker
  processes, one thread each, `workers` of them, default one per core; closed at the end), or on
  the running scheduler at `scheduler` (``tcp://HOST:PORT``; left running). Start one on a machine
  with ``dask scheduler`` and ``dask worker tcp://HOST:8786 --nthreads 1`` per worker process
  (dask-jobqueue for SLURM/PBS, dask-kubernetes alike); every worker needs kernel_drake installed.
* `evaluate_points(client, tasks, on_result)`: submits one task per point
  (`kernel_drake.studies.points.run_point`, key ``point-<key>``) and hands each result to `on_result`
  as it finishes, a failure included: an exception outside the point's own evaluation is an
  `error` row with its last line; a point whose worker dies (killed, out of memory) is run again
  on another worker once by the scheduler (`LOCAL_CONFIG`: allowed-failures 1; a cluster of your
  own: set ``DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES=1`` where the scheduler starts, Dask's
  default is 3) and then recorded as `error`. Each worker holds only the point it runs
  (worker-saturation 1.0), so a dying worker takes no other point with it. A worker that stops
  answering (stopped, hung, cut off) does not hang the study: if no point finishes within the
  deadline (`point_deadline_s`: the longest wall-time budget of the points, stop.max_wall_time_s,
  plus a minute; `--point-timeout`), it stops with `StudyStalled` (one line, exit code 3), the
  points finished so far kept. While other workers still finish points, Dask's own deadline
  applies: the scheduler drops a worker whose heartbeats stop for its worker-ttl (5 minutes by
  default, ``distributed.scheduler.worker-ttl``) and runs its point on another (a retry, as above).
* `Progress`: a bar (tqdm: done, failed, remaining, ETA) on a terminal, else one line per ~5 %.
* `run_study(study, ...)`: all of it, with the store (`kernel_drake.studies.store`) and the plots
  (`kernel_drake.studies.plots`); returns the results table as a pandas DataFrame.
"""

from __future__ import annotations

import contextlib
import importlib.util
import logging
import math
import os
import shutil
import signal
import socket
import sys
import threading
import time
import warnings
from collections.abc import Mapping
from pathlib import Path

import dask
import pandas as pd
from distributed import Client, KilledWorker, LocalCluster, as_completed
from distributed.comm import parse_address
from distributed.comm.addressing import parse_host_port
from distributed.diagnostics.plugin import WorkerPlugin
from tqdm import tqdm

from kernel_drake.config import StoppedEarly
from kernel_drake.outputs import OutputDirectory
from kernel_drake.studies.evaluations import EVALUATIONS, Evaluation
from kernel_drake.studies.plots import write_plots
from kernel_drake.studies.points import PointTask, expand, last_line, record, run_point
from kernel_drake.studies.spec import Study, StudyError, load_study
from kernel_drake.studies.store import StudyStore, status_counts

# One retry of a point whose worker died; a worker holds only the point it runs; no statistical
# profiler in the workers (10 ms stack samples of a Python-heavy simulation cost a few percent).
LOCAL_CONFIG = {
    "distributed.scheduler.allowed-failures": 1,
    "distributed.scheduler.worker-saturation": 1.0,
    "distributed.worker.profile.enabled": False,
}
FAILED = ("invalid", "blew_up", "error")  # `stopped` is an outcome (a stop criterion was met), not a failure
PARENT_POLL_S = 0.2  # how often a local worker checks that its command is still there
CONNECT_TIMEOUT_S = 10.0  # the scheduler's connect and handshake, and then the first worker
LOCAL_DASHBOARD = "127.0.0.1:8787"  # a LocalCluster's dashboard listens on this machine only
PROGRESS_LINES = 20  # one plain line per 5 %
STALL_MARGIN_S = 60.0  # beyond a point's wall-time budget: its start, the transfer of its result
POLL_S = 0.05  # how often a study looks for finished points


def default_workers() -> int:
    """One worker per core this process may use."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


class IgnoreInterrupts(WorkerPlugin):
    """A local worker ignores SIGINT: Ctrl-C in the terminal stops the study (the client), which
    closes the workers, instead of interrupting each with a traceback of its own."""

    name = "kernel_drake.ignore_interrupts"

    def setup(self, worker):
        """Ignore SIGINT in the worker (where it runs in the main thread)."""
        with contextlib.suppress(ValueError):  # not the main thread: nothing to do
            signal.signal(signal.SIGINT, signal.SIG_IGN)


class EndWithCommand(WorkerPlugin):
    """A local worker ends when the command that started it is gone: a command killed with SIGKILL
    (which closes nothing) leaves no worker behind, computing and logging into its terminal."""

    name = "kernel_drake.end_with_command"

    def setup(self, worker):
        """Watch, from a daemon thread, that the worker's parent process is still the command."""
        command = os.getppid()

        def watch():
            while os.getppid() == command:
                time.sleep(PARENT_POLL_S)
            os._exit(0)  # nothing of the command is left to report to

        threading.Thread(target=watch, name="end-with-command", daemon=True).start()


def _probe(scheduler: str, timeout_s: float) -> None:
    """A TCP scheduler answers (Dask's handshake: the server writes first) within `timeout_s`
    of the connect; Dask's own timeout covers the connect only, not a server that never answers."""
    try:
        protocol, location = parse_address(scheduler)
        host, port = parse_host_port(location)
    except (ValueError, TypeError):
        return  # Dask says why, on connecting
    if protocol != "tcp":
        return
    deadline = time.monotonic() + timeout_s
    try:
        with socket.create_connection((host, port), timeout=timeout_s) as probe:
            probe.settimeout(max(deadline - time.monotonic(), 0.01))
            if not probe.recv(1):
                raise StudyError(f"--scheduler {scheduler[:80]}: closed the connection without a handshake")
    except TimeoutError:
        raise StudyError(f"--scheduler {scheduler[:80]}: no Dask handshake within {timeout_s:g} s") from None
    except OSError as error:
        raise StudyError(f"--scheduler {scheduler[:80]}: cannot connect: {error.strerror or error}") from None


def _connect(scheduler: str, timeout_s: float) -> Client:
    _probe(scheduler, timeout_s)
    try:
        client = Client(scheduler, timeout=f"{timeout_s}s")
    except Exception as error:  # an address Dask cannot parse, refused, timed out
        raise StudyError(f"--scheduler {scheduler[:80]}: cannot connect: {last_line(error)}") from None
    try:
        client.wait_for_workers(1, timeout=timeout_s)
    except (TimeoutError, OSError):
        client.close()
        raise StudyError(f"--scheduler {scheduler[:80]}: no worker joined in {timeout_s:g} s") from None
    return client


@contextlib.contextmanager
def cluster_client(*, workers: int | None = None, scheduler: str | None = None, dashboard_address: str | None = LOCAL_DASHBOARD,
                   timeout_s: float = CONNECT_TIMEOUT_S):  # fmt: skip
    """A Client on the scheduler at `scheduler`, or on a new LocalCluster of `workers` processes
    (one thread each, on 127.0.0.1, its dashboard at `dashboard_address`) closed when the block ends."""
    if scheduler is not None:
        client = _connect(scheduler, timeout_s)
        try:
            yield client
        finally:
            client.close()
        return
    n = workers or default_workers()
    if not 1 <= n <= 1024:
        raise StudyError(f"--workers: {n}: between 1 and 1024")
    with dask.config.set(LOCAL_CONFIG), warnings.catch_warnings():
        warnings.filterwarnings("ignore", "Port .* is already in use")  # then another: the line printed says which
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                               dashboard_address=dashboard_address, silence_logs=logging.CRITICAL)  # fmt: skip
    client = Client(cluster)
    try:
        client.register_plugin(IgnoreInterrupts())
        client.register_plugin(EndWithCommand())
        yield client
    finally:
        client.close()
        cluster.close()


def describe(client: Client) -> dict:
    """The cluster as study.json records it: scheduler address, workers, the dashboard's address and
    whether it shows anything (a local scheduler draws it only with bokeh installed)."""
    info, local = client.scheduler_info(), isinstance(getattr(client, "cluster", None), LocalCluster)
    link = client.dashboard_link if "dashboard" in info.get("services", {}) else None
    drawn = link is not None and (not local or importlib.util.find_spec("bokeh") is not None)
    return {"scheduler": client.scheduler.address, "workers": len(info["workers"]), "local": local,
            "dashboard": link, "dashboard_drawn": drawn}  # fmt: skip


def _cluster_line(cluster: dict) -> str:
    dashboard = cluster["dashboard"] or "none"
    if cluster["dashboard"] and not cluster["dashboard_drawn"]:
        dashboard += " (empty here: pip install bokeh to draw it)"
    kind = "LocalCluster" if cluster["local"] else "cluster"
    return f"{kind}: {cluster['workers']} workers, scheduler {cluster['scheduler']}, dashboard {dashboard}"


class Progress:
    """Done, failed and remaining points with an ETA: a tqdm bar on a terminal, else a line per ~5 %."""

    def __init__(self, total: int, *, done: int = 0, stream=None, label: str = "study", unit: str = "points"):
        self.total, self.done, self.failed, self.label, self.unit = total, done, 0, label, unit
        self.stream = stream or sys.stdout
        self.start, self.first = time.perf_counter(), done
        self.bar = None
        if self.stream.isatty():
            wide = shutil.get_terminal_size((0, 0)).columns > 0  # else (a terminal of no size) tqdm draws nothing
            self.bar = tqdm(total=total, initial=done, file=self.stream, desc=label, unit=unit.removesuffix("s"),
                            dynamic_ncols=wide, ncols=None if wide else 100)  # fmt: skip
        self._shown = self._step()

    def _step(self) -> int:
        return math.floor(PROGRESS_LINES * self.done / self.total) if self.total else PROGRESS_LINES

    def update(self, status: str) -> None:
        """Count one finished point of `status`; advance the bar, or print a line at each ~5 % step and at the end."""
        self.done += 1
        self.failed += status in FAILED
        remaining = self.total - self.done
        if self.bar is not None:
            self.bar.set_postfix(failed=self.failed, remaining=remaining, refresh=False)
            self.bar.update(1)
            return
        if self._step() > self._shown or remaining == 0:
            self._shown = self._step()
            elapsed = time.perf_counter() - self.start
            eta = elapsed / (self.done - self.first) * remaining
            print(f"{self.label}: {self.done}/{self.total} {self.unit} ({100 * self.done / self.total:.0f} %), "
                  f"{self.failed} failed, {remaining} remaining, ETA {eta:.0f} s", file=self.stream, flush=True)  # fmt: skip

    def close(self) -> None:
        """Close the tqdm bar, if there is one."""
        if self.bar is not None:
            self.bar.close()


def _failed(task: PointTask, reason: str) -> dict:
    return {"record": record(task.key, task.evaluate, task.overrides, "error", reason, None), "arrays": None,
            "timing": {"wall_s": None, "worker": None}}  # fmt: skip


def _result(future, task, failed=_failed) -> dict:
    try:
        return future.result()
    except KilledWorker:
        return failed(task, "its worker died (killed, or out of memory), and again on the retry")
    except Exception as error:  # raised outside the function's own guard (serialisation, the worker)
        return failed(task, last_line(error))


class StudyStalled(StoppedEarly):
    """No point finished within the deadline (`point_deadline_s`): a worker stopped answering (it
    was stopped, hangs, its machine went away) or a point ran far past its wall-time budget."""


def point_deadline_s(tasks) -> float:
    """How long a study waits for its next point to finish: the longest wall-time budget of its
    points (their scenarios' stop.max_wall_time_s: a run stops itself there) and STALL_MARGIN_S."""
    return max((task.wall_budget_s for task in tasks), default=0.0) + STALL_MARGIN_S


def _completed(futures, timeout_s: float, total: int):
    """The futures as they finish; StudyStalled if none finishes for `timeout_s` while some run."""
    pending, done, last = as_completed(futures), 0, time.monotonic()
    while not pending.is_empty():
        batch = pending.next_batch(block=False)
        if not batch:
            if time.monotonic() - last > timeout_s:
                raise StudyStalled(
                    f"no point finished in {timeout_s:g} s (--point-timeout): a worker stopped answering, or a point "
                    f"ran past its wall-time budget; {done} of the {total} points to run finished and are kept; "
                    "rerun to continue"
                )
            time.sleep(POLL_S)
            continue
        last, done = time.monotonic(), done + len(batch)
        yield from batch


def evaluate_points(client: Client, tasks: list[PointTask], on_result, *, progress: Progress | None = None,
                    timeout_s: float | None = None) -> None:  # fmt: skip
    """Run `tasks` on the cluster; `on_result(result)` for each as it finishes (module docstring).
    StudyStalled if no point finishes for `timeout_s` (default `point_deadline_s(tasks)`)."""
    timeout_s = point_deadline_s(tasks) if timeout_s is None else timeout_s
    keys = [f"point-{t.key}" for t in tasks]
    evaluate_tasks(client, run_point, tasks, keys, on_result, failed=_failed, status=lambda r: r["record"]["status"],
                   progress=progress, timeout_s=timeout_s)  # fmt: skip


def evaluate_tasks(client: Client, function, tasks: list, keys: list[str], on_result, *, failed, status,
                   progress: Progress | None, timeout_s: float) -> None:  # fmt: skip
    """`function(task)` of each task on the cluster (Dask keys `keys`); `on_result(result)` for each
    as it finishes, `failed(task, reason)` its result when it raised outside the function's own
    guard or its worker died, `status(result)` what `progress` counts. StudyStalled if none
    finishes for `timeout_s`; the unfinished ones are cancelled when it returns or raises."""
    futures = client.map(function, tasks, key=keys)
    by_key = {future.key: task for future, task in zip(futures, tasks)}
    try:
        for future in _completed(futures, timeout_s, len(tasks)):
            result = _result(future, by_key[future.key], failed)
            on_result(result)
            if progress is not None:
                progress.update(status(result))
            future.release()
    finally:
        client.cancel([f for f in futures if not f.done()])


def _plan(points, store: StudyStore, study: Study, fresh: bool) -> tuple[list[PointTask], list, int]:
    """(the tasks to run: one per key not on disk, all with `fresh`; the invalid points to record
    without running; how many unique points are on disk already)."""
    tasks, invalid, seen, reused = [], [], set(), 0
    for point in points:
        if point.key in seen:
            continue
        seen.add(point.key)
        store.check_replaceable(point.key)  # a rerun writes over nothing it did not write
        if not fresh and store.done(point.key, logs=study.logs):
            reused += 1
        elif point.task is None:
            invalid.append(point)
        else:
            tasks.append(point.task)
    return tasks, invalid, reused


def _on_cluster(client: Client, study: Study, tasks, keep, *, done: int, stream, log, timeout_s) -> dict:
    """Run `tasks` on `client` with a progress display; the cluster as study.json records it."""
    cluster = describe(client)
    log(_cluster_line(cluster))
    progress = Progress(done + len(tasks), done=done, stream=stream, label=study.name)
    try:
        evaluate_points(client, tasks, keep, progress=progress, timeout_s=timeout_s)
    finally:
        progress.close()
    return cluster


def run_study(study, *, out_dir=None, workers: int | None = None, scheduler: str | None = None,
              client: Client | None = None, fresh: bool = False, plots: bool = True, log=print,
              stream=None, dashboard_address: str | None = LOCAL_DASHBOARD,
              evaluations: Mapping[str, Evaluation] = EVALUATIONS, point_timeout_s: float | None = None) -> pd.DataFrame:  # fmt: skip
    """Run a study (a `Study` or a study file) and return its results table (results.csv's rows).

    `out_dir` (default out/studies/<name>/) keeps every point as it finishes; a point on disk is
    not run again unless `fresh`. The points run on `client` if given, else on the scheduler at
    `scheduler`, else on a LocalCluster of `workers` processes. A bad study, a directory that is
    not a study's or a cluster that cannot be reached raise before anything is written. Ctrl-C
    (KeyboardInterrupt) stops it; the points finished so far are kept and results.csv lists them.
    `log` prints the lines that say what runs where; `stream` takes the progress (default stdout).
    The table's `attrs` hold the counts: points, ran, reused, and the output directory.
    `evaluations` holds the study's `evaluate` (`kernel_drake.studies.evaluations`). If no point
    finishes for `point_timeout_s` (default `point_deadline_s`: the longest wall-time budget of its
    points and a minute), it stops with StudyStalled, the points finished so far kept and listed.
    """
    study = study if isinstance(study, Study) else load_study(study, evaluations)
    points = expand(study, evaluations, log=log)
    if not any(point.task for point in points):
        raise StudyError(f"no point is a valid scenario; the first: {points[0].reason}", source=study.path)
    store = StudyStore(out_dir or Path("out") / "studies" / study.name).check()
    tasks, invalid, reused = _plan(points, store, study, fresh)
    log(f"study {study.name}: {len(points)} points, {reused} on disk, {len(tasks)} to run"
        + (f", {len(invalid)} invalid" if invalid else "") + f"; out {store.directory}")  # fmt: skip
    if store.rejected:
        first = next(iter(store.rejected.values()))
        log(
            f"{len(store.rejected)} point files on disk are not as a study writes them and run again; the first: {first}"
        )
    cluster, ran = {}, 0

    def keep(result):
        nonlocal ran
        store.write_point(result)
        ran += 1

    if client is not None or not tasks:
        connection = contextlib.nullcontext(client)
    else:
        connection = cluster_client(workers=workers, scheduler=scheduler, dashboard_address=dashboard_address)
    with connection as c:
        store.open()
        for point in invalid:
            store.write_invalid(point, study.evaluate)
        try:
            if tasks:
                cluster = _on_cluster(c, study, tasks, keep, done=reused + len(invalid), stream=stream, log=log,
                                      timeout_s=point_timeout_s)  # fmt: skip
        finally:
            table = store.table(study, points)
            store.write_table(table)
            store.write_study(study, cluster=cluster, counts={**status_counts(table), "ran": ran, "reused": reused})
    if plots:  # replaced as a whole (kernel_drake.outputs): no figure of an earlier run stays
        with OutputDirectory(store.directory / "plots") as staging:
            write_plots(table, study, staging)
    table.attrs.update(points=len(points), ran=ran, reused=reused, out_dir=str(store.directory))
    return table
