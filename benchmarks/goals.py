"""The speed goals of `python -m benchmarks`, measured in the same run as the rest:

* every paper scenario within `MAX_OVER_FLOOR` × the floor this design allows: the all-C++
  reference diagram (the same push by our PushSource, the same continuous plant, the same
  integrator) plus the minimal Python sensor (`benchmarks.reference.MinimalSensor`: one discrete
  update per sample copying one joint's reaction wrench), median wall times of interleaved runs
  (`benchmarks.profiling.timed_side_by_side`), the CPU-time ratio beside it;
* every paper push scenario within `MAX_OVER_REFERENCE` × the all-C++ reference with the push;
* at most `MAX_CALLS_PER_SIM_S` Python calls per simulated second in a paper push scenario,
  counted as `benchmarks.profiling.profile_calls` counts them (cProfile, during the simulation);
* a study point (`kernel_drake.studies.points.run_point`: the point's scenario parsed, validated and
  hashed, simulated, summarised) within `MAX_POINT_OVER_SIMULATE` × a bare `simulate()` of the same,
  already loaded scenario (`bench_study_point`, alternating the two).

`goals(result)` gives one row per goal for the report.
"""

from __future__ import annotations

import time

import numpy as np

from kernel_drake.data import DIAGRAMS_DIR
from kernel_drake.sim.builder import simulate
from kernel_drake.sim.scenario import loads_scenario
from kernel_drake.studies.points import expand, run_point
from kernel_drake.studies.spec import loads_study

MAX_OVER_FLOOR = 1.5
MAX_OVER_REFERENCE = 3.0
MAX_CALLS_PER_SIM_S = 30_000
MAX_POINT_OVER_SIMULATE = 1.05
POINT_STUDY = """name: bench_point
base: paper_frontal_push.yaml
axes: [{field: "pushes[0].peak_N", values: [12.0]}]
"""


def bench_study_point(*, reps: int, log=print) -> dict:
    """A study point against a bare simulate() of its scenario: `reps` of each, alternating, in
    this process; wall times in s (medians and all)."""
    study = loads_study(POINT_STUDY, source="<benchmark>", directory=DIAGRAMS_DIR)
    task = expand(study)[0].task
    scenario = loads_scenario(task.base_text, source=task.source, overrides=task.overrides)
    run_point(task), simulate(scenario)  # warm-up
    point_s, simulate_s = [], []
    for _ in range(reps):
        start = time.perf_counter()
        run_point(task)
        point_s.append(time.perf_counter() - start)
        start = time.perf_counter()
        simulate(scenario)
        simulate_s.append(time.perf_counter() - start)
    result = {
        "scenario": "paper_frontal_push, pushes[0].peak_N = 12",
        "point_wall_s_median": float(np.median(point_s)),
        "simulate_wall_s_median": float(np.median(simulate_s)),
        "point_wall_s_runs": point_s,
        "simulate_wall_s_runs": simulate_s,
    }
    result["point_over_simulate"] = result["point_wall_s_median"] / result["simulate_wall_s_median"]
    log(f"  study point {result['point_wall_s_median']:.3f} s, simulate() {result['simulate_wall_s_median']:.3f} s: "
        f"{result['point_over_simulate']:.3f}×")  # fmt: skip
    return result


def _row(goal: str, measured: str, value: float, limit: float) -> dict:
    return {"goal": goal, "measured": measured, "value": value, "limit": limit, "met": bool(value <= limit)}


def goals(result: dict) -> list[dict]:
    """One row per goal: what, the measured figure, the limit, met or not."""
    rows = []
    for r in result["paper_scenarios"]:
        if "ours_over_floor" in r:
            rows.append(_row(f"{r['scenario']}: ours / the floor (reference + minimal Python sensor) ≤ {MAX_OVER_FLOOR}×",
                             f"{r['ours_over_floor']:.2f}× ({r['ours']['wall_s_median']:.3f} s / "
                             f"{r['floor']['wall_s_median']:.3f} s; CPU time {r['ours_over_floor_cpu']:.2f}×)",
                             r["ours_over_floor"], MAX_OVER_FLOOR))  # fmt: skip
    for r in (r for r in result["paper_scenarios"] if r["pushes"]):
        what = "the same push"
        rows.append(_row(f"{r['scenario']}: ours / all-C++ reference ({what}) ≤ {MAX_OVER_REFERENCE}×",
                         f"{r['ours_over_reference_push']:.2f}× ({r['ours']['wall_s_median']:.3f} s / "
                         f"{r['reference_push']['wall_s_median']:.3f} s; CPU time "
                         f"{r.get('ours_over_reference_push_cpu', float('nan')):.2f}×)", r["ours_over_reference_push"],
                         MAX_OVER_REFERENCE))  # fmt: skip
    for r in result["paper_scenarios"]:
        if r["pushes"]:
            calls = r["python_calls"]["all_python_calls_per_sim_s"]
            rows.append(_row(f"{r['scenario']}: Python calls per simulated second ≤ {MAX_CALLS_PER_SIM_S:,}",
                             f"{calls:,.0f}", calls, MAX_CALLS_PER_SIM_S))  # fmt: skip
    point = result.get("study_point")
    if point:
        rows.append(_row(f"a study point / a bare simulate() of its scenario ≤ {MAX_POINT_OVER_SIMULATE}×",
                         f"{point['point_over_simulate']:.3f}× ({point['point_wall_s_median']:.3f} s / "
                         f"{point['simulate_wall_s_median']:.3f} s)", point["point_over_simulate"],
                         MAX_POINT_OVER_SIMULATE))  # fmt: skip
    return rows
