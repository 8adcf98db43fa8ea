"""A set of scenario files run as study points: the commands that run several shipped scenarios
(`kernel-drake drill`, `kernel-drake contact`) run them on the study engine, so ``--workers`` and
``--scheduler`` work on them as on a study.

* `scenario_tasks(loaded, evaluation, overrides, texts)`: one `PointTask` per (path, scenario),
  carrying the file's text (or the scenario text given in `texts`, for a scenario made in code),
  its path and the overrides (`overrides`, or an item's own as its third element: (path, scenario,
  overrides)); a worker resolves it as `run_point` does; its key is the scenario's `point_key`.
* `run_scenarios(loaded, evaluation, ...)`: the tasks on a Dask cluster (`cluster_client`: a
  LocalCluster of `workers` processes, or the scheduler at `scheduler`), the runner's `Progress`
  (count, failed, ETA) while they run, and the results (`run_point`'s: record, arrays, timing) in
  the order of `loaded`, whatever order they finished in. Nothing is kept on disk: the command
  writes its own outputs from them. A scenario that the same set holds twice runs once.

A point that is invalid on the worker (a model that does not load) is a `ScenarioError` naming the
file; one that raised is a `ScenarioSetError` with its last line. A run that blew up or stopped
early is a result like any other (its record's status and reason say so).
"""

from __future__ import annotations

from pathlib import Path

from kernel_drake.config import read_text
from kernel_drake.sim.scenario import ScenarioError
from kernel_drake.studies.evaluations import Evaluation
from kernel_drake.studies.points import PointTask, point_key
from kernel_drake.studies.runner import Progress, cluster_client, describe, evaluate_points


class ScenarioSetError(RuntimeError):
    """A scenario of the set raised on its worker (not an input error): its file and the last line."""


def scenario_tasks(loaded, evaluation: Evaluation, overrides=(), texts=None) -> list[PointTask]:
    """One task per (path, scenario) of `loaded`, the scenario as `path` (or the text of `texts` in the
    same place, loaded as from `path`) with `overrides` (or the item's own, a third element) resolves it."""
    tasks = []
    for i, (path, scenario, *own) in enumerate(loaded):
        text = read_text(path, error=ScenarioError) if texts is None else texts[i]
        key = point_key(scenario, evaluation.name)
        mine = tuple(own[0] if own else overrides)
        tasks.append(PointTask(key, text, str(path), mine, evaluation.name, evaluation.function))
    return tasks


def _checked(result: dict, path) -> dict:
    status, reason = result["record"]["status"], result["record"]["reason"]
    if status == "invalid":
        raise ScenarioError(f"{path}: {reason}")
    if status == "error":
        raise ScenarioSetError(f"{path}: {reason}")
    return result


def run_scenarios(loaded, evaluation: Evaluation, *, overrides=(), workers: int | None = None,
                  scheduler: str | None = None, label: str = "scenarios", log=print, texts=None) -> list[dict]:  # fmt: skip
    """Run every (path, scenario) of `loaded` on the study engine; their results in that order (module docstring)."""
    tasks = scenario_tasks(loaded, evaluation, overrides, texts)
    unique = list({task.key: task for task in tasks}.values())
    results = {}
    with cluster_client(workers=workers, scheduler=scheduler, dashboard_address=None) as client:
        cluster = describe(client)
        where = "a LocalCluster" if cluster["local"] else f"the cluster at {cluster['scheduler']}"
        n = cluster["workers"]
        log(f"{label}: {len(unique)} scenario{'s' * (len(unique) != 1)} on {where} of {n} worker{'s' * (n != 1)}")
        progress = Progress(len(unique), label=label, unit="scenarios")
        try:
            evaluate_points(client, unique, lambda r: results.__setitem__(r["record"]["key"], r), progress=progress)
        finally:
            progress.close()
    return [_checked(results[task.key], Path(task.source)) for task in tasks]
