"""Section 7 of the benchmark: a study on Dask against the same points run serially, and against
the same points on plain processes (the bound the cores give), and the per-point overhead of the
study machinery (`kernel_drake.studies.runner`)."""

from __future__ import annotations

import multiprocessing
import os
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from kernel_drake.data import DIAGRAMS_DIR
from kernel_drake.experiments.study_evaluations import STUDY_EVALUATIONS
from kernel_drake.studies import runner as study_dask
from kernel_drake.studies.points import expand, run_point
from kernel_drake.studies.spec import STUDIES_DIR, load_study, loads_study

STUDY_TEXT = """name: bench_study
base: paper_frontal_push.yaml
axes: [{{field: "pushes[0].peak_N", range: {{start: 1.0, stop: 40.0, num: {points}}}}}]
"""


def _timed_study(study, **options) -> tuple[float, list]:
    """(wall s of run_study, the points' own wall times in the workers)."""
    with open(os.devnull, "w") as quiet:
        start = time.perf_counter()
        table = study_dask.run_study(study, plots=False, fresh=True, log=lambda *_: None, stream=quiet, **options)
        return time.perf_counter() - start, table["wall_s"].tolist()


def _overhead(wall_s: float, point_walls: list, workers: int) -> float:
    """Per point, the worker time the machinery costs beyond the points' own: (workers × wall − Σ) / n (s)."""
    return (workers * wall_s - sum(point_walls)) / len(point_walls)


def _plain_processes_s(tasks, workers: int) -> float:
    """Wall s of the same points on `workers` plain processes (no scheduler, no store, warmed):
    what the cores give at once, the bound of any engine's scaling here."""
    with ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn")) as pool:
        list(pool.map(run_point, tasks[:workers]))  # imports and first builds
        start = time.perf_counter()
        list(pool.map(run_point, tasks))
        return time.perf_counter() - start


def bench_study(*, points: int = 40, workers: int = 2, log=print) -> dict:
    """A study of `points` frontal pushes (3 s paper scenarios) run serially here (`run_point` one
    after another), then on a new LocalCluster of `workers` (started and closed: `cold`) and on a
    started, warmed one (`warm`, the faster of two runs); the 200 kinematic points of the
    start-posture sensitivity on the warm one (the per-point cost of scheduling, serialisation and
    writing, next to nothing to compute). Wall times in s, overheads in ms per point."""
    study = loads_study(STUDY_TEXT.format(points=points), source="<benchmark>", directory=DIAGRAMS_DIR)
    start = time.perf_counter()
    tasks = [point.task for point in expand(study)]
    expand_s = time.perf_counter() - start
    start = time.perf_counter()
    serial_walls = [run_point(task)["timing"]["wall_s"] for task in tasks]
    serial_s = time.perf_counter() - start
    log(f"  serial: {points} points in {serial_s:.2f} s")
    with tempfile.TemporaryDirectory(prefix="bench_study_") as tmp:
        cold_s, _ = _timed_study(study, workers=workers, out_dir=Path(tmp) / "cold", dashboard_address="127.0.0.1:0")
        with study_dask.cluster_client(workers=workers, dashboard_address="127.0.0.1:0") as client:
            client.gather(client.map(run_point, tasks[:workers], pure=False))  # imports and first builds
            warm_s, warm_walls = min(_timed_study(study, client=client, out_dir=Path(tmp) / f"warm{i}") for i in (0, 1))
            sensitivity = load_study(STUDIES_DIR / "start_sensitivity.yaml", STUDY_EVALUATIONS)
            tiny_s, tiny_walls = _timed_study(
                sensitivity, client=client, out_dir=Path(tmp) / "tiny", evaluations=STUDY_EVALUATIONS
            )
    plain_s = _plain_processes_s(tasks, workers)
    point_s = float(np.median(serial_walls))
    result = {
        "points": points, "workers": workers, "scenario": "paper_frontal_push (3 s)", "serial_s": serial_s,
        "point_wall_s_median": point_s, "expand_ms_per_point": 1e3 * expand_s / points,
        "cold_s": cold_s, "warm_s": warm_s, "plain_s": plain_s, "plain_over_serial": plain_s / serial_s, "cold_over_serial": cold_s / serial_s, "warm_over_serial": warm_s / serial_s,
        "efficiency_cold": serial_s / (workers * cold_s), "efficiency_warm": serial_s / (workers * warm_s),
        "overhead_ms_per_point_warm": 1e3 * _overhead(warm_s, warm_walls, workers),
        "point_wall_s_median_on_workers": float(np.median(warm_walls)),
        "tiny_points": len(tiny_walls), "tiny_s": tiny_s, "tiny_point_ms_median": 1e3 * float(np.median(tiny_walls)),
        "overhead_ms_per_point": 1e3 * _overhead(tiny_s, tiny_walls, workers), "load_average": os.getloadavg(),
    }  # fmt: skip
    result["overhead_fraction_of_paper_scenario"] = result["overhead_ms_per_point"] / 1e3 / point_s
    log(f"  {workers} workers: {cold_s:.2f} s with the cluster's start ({result['cold_over_serial']:.2f}× serial), "
        f"{warm_s:.2f} s warm ({result['warm_over_serial']:.2f}×); overhead {result['overhead_ms_per_point']:.1f} ms "
        f"per point ({100 * result['overhead_fraction_of_paper_scenario']:.1f} % of a 3 s paper scenario)")  # fmt: skip
    return result
