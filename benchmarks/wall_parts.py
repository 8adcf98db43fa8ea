"""Where a timed run's wall time goes, part by part: ours, watched and the floor, interleaved.

The benchmark's timed run (`benchmarks.profiling.advance`) is Initialize + AdvanceTo(T) + the work
left for after the run (`benchmarks.profiling.after_run`) over the scenario's whole duration; the
instruction counts of `benchmarks.count_run` are AdvanceTo only, over a fraction of it. This times
each part on its own (`time.perf_counter`), the variants interleaved (one of each in turn, after a
warm-up each), medians of `--reps`:

* ``make``: `make_simulator` (the Simulator, the start state, the servo's latch) or the floor's
  `make_reference_simulator`;
* ``initialize``: `Simulator.Initialize`;
* ``advance``: `Simulator.AdvanceTo(T)`;
* ``after``: the monitors' pose errors from the logs (ours and watched only).

Also the Python crossings per simulated second of each kind: the watchdog's monitor calls (one per
integrator step), and the calls into our systems' entry points (`benchmarks.profiling.profile_calls`).

    python -m benchmarks.wall_parts paper_three_kernels [--reps 5] [--duration 3]
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import time

import numpy as np

from benchmarks.profiling import after_run, integrator_stats, profile_calls
from benchmarks.reference import build_reference, desired_trajectory, make_reference_simulator
from kernel_drake.experiments import paper
from kernel_drake.robot.arm import quiet_continuous_joint_limits
from kernel_drake.sim.builder import build_diagram, make_simulator, run_built
from kernel_drake.sim.scenario import load_scenario
from kernel_drake.systems.watchdog import Watchdog

PARTS = ("make", "initialize", "advance", "after")


def _timed_parts(make, monitor, after, duration_s) -> dict:
    """One run's parts, each timed alone (s); `monitor(diagram_simulator)` sets a monitor, if any."""
    gc.collect()
    clock = time.perf_counter
    t0 = clock()
    simulator = make()
    if monitor is not None:
        monitor(simulator)
    t1 = clock()
    simulator.Initialize()
    t2 = clock()
    simulator.AdvanceTo(duration_s)
    t3 = clock()
    if after is not None:
        after(simulator)
    t4 = clock()
    return {"make": t1 - t0, "initialize": t2 - t1, "advance": t3 - t2, "after": t4 - t3,
            **integrator_stats(simulator)}  # fmt: skip


def variants(name: str, duration_s: float | None = None) -> tuple[dict, float]:
    """{label: (make, monitor, after)} for ours, watched and the floor of a paper scenario, and T."""
    scenario = load_scenario(paper.scenario_path(name))
    T = scenario.duration_s if duration_s is None else duration_s
    diagram, handles = build_diagram(scenario)
    run = run_built(scenario, diagram, handles)
    reference = build_reference(scenario, desired_trajectory(run), push=True, sensor="minimal")

    def watch(simulator):
        watchdog = Watchdog(diagram, handles, scenario.stop)
        simulator.set_monitor(watchdog)
        watchdog.start()

    make = lambda: make_simulator(scenario, diagram, handles)  # noqa: E731
    after = after_run(handles)
    return {
        "ours": (make, None, after),
        "watched": (make, watch, after),
        "floor": (lambda: make_reference_simulator(scenario, reference), None, None),
    }, T


def measure(name: str, *, reps: int = 5, duration_s: float | None = None) -> dict:
    """Median parts (s) of each variant over `reps` interleaved runs, and the Python calls per simulated second."""
    made, T = variants(name, duration_s)
    runs = {label: [] for label in made}
    with quiet_continuous_joint_limits():
        for make, monitor, after in made.values():
            _timed_parts(make, monitor, after, T)  # warm-up
        for _ in range(reps):
            for label, (make, monitor, after) in made.items():
                runs[label].append(_timed_parts(make, monitor, after, T))
        calls = {label: profile_calls(made[label][0], T)[0] for label in ("ours", "floor")}
    out = {"scenario": name, "duration_s": T, "reps": reps, "load_average": os.getloadavg()}
    for label, rows in runs.items():
        parts = {part: float(np.median([row[part] for row in rows])) for part in PARTS}
        total = [sum(row[part] for part in PARTS) for row in rows]
        out[label] = {**parts, "total": float(np.median(total)), "steps": rows[0]["steps"],
                      "derivative_evaluations": rows[0]["derivative_evaluations"]}  # fmt: skip
    for label in ("ours", "floor"):
        systems = calls[label]["systems"]
        out[label]["python_calls_per_sim_s"] = {s: b["calls_per_sim_s"] for s, b in systems.items()}
    out["watched"]["monitor_calls_per_sim_s"] = out["watched"]["steps"] / T
    return out


def main(argv=None) -> int:
    """Print the parts of each variant (JSON)."""
    parser = argparse.ArgumentParser(prog="python -m benchmarks.wall_parts", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    parser.add_argument("scenario", choices=paper.EXPERIMENTS)
    parser.add_argument("--reps", type=int, default=5)
    parser.add_argument("--duration", type=float, default=None, help="simulated seconds (default: the scenario's)")
    args = parser.parse_args(argv)
    print(json.dumps(measure(args.scenario, reps=args.reps, duration_s=args.duration), indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
