"""Wall-time and Python-call measurements of simulations, for `benchmarks.benchmark`.

* timing: `advance` (one simulation), `timed_runs` (a warm-up, then the median of fresh runs),
  `median_build`, `per_call_us` (µs per call of a Python function);
* counting: `profile_calls` (cProfile: the Python calls Drake makes into each of our systems),
  `count_per_instance` (the same per system instance: the two monitors apart);
* `entry_point_wall_times`: where one run's wall time goes, by the entry points Drake calls in
  our systems (`ENTRY_POINTS`).
"""

from __future__ import annotations

import contextlib
import cProfile
import gc
import pstats
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np

import kernel_drake
from kernel_drake.sim.builder import build_diagram, make_simulator
from kernel_drake.sim.results import logged_pose_errors
from kernel_drake.sim.scenario import Scenario
from kernel_drake.systems.force_sensor import ForceSensorModel
from kernel_drake.systems.kernel_source import KernelTrajectorySource
from kernel_drake.systems.monitor import OrientationErrorMonitor
from kernel_drake.systems.pushes import PushSource
from kernel_drake.systems.servo import SaturationFlags_, ServoModelTerms_

SYSTEMS_DIR = Path(kernel_drake.__file__).resolve().parent / "systems"
# Module of each of our Python systems (cProfile groups its functions by file).
SYSTEM_MODULES = {
    "kernel_source": "kernel_source.py",
    "servo": "servo.py",
    "force_sensor": "force_sensor.py",
    "pushes": "pushes.py",
    "monitor": "monitor.py",
}
# Each of our systems: its class and the methods Drake calls (events, derivatives, outputs). A
# method the class does not have is skipped (names change as the systems do).
ENTRY_POINTS = {
    "servo": (ServoModelTerms_[float], ("_calc_tau_model",)),
    "servo.saturated": (SaturationFlags_[float], ("_calc_saturated",)),
    "force_sensor": (ForceSensorModel, ("_sample",)),
    "kernel_source": (KernelTrajectorySource, ("_calc_x_desired", "_update_anchor")),
    "monitor": (OrientationErrorMonitor, ("_calc_pose_error",)),
    "pushes": (PushSource, ("_calc_spatial_forces", "_calc_force_W")),
}


# --------------------------------------------------------------------------------------------
# Timing
# --------------------------------------------------------------------------------------------
def advance(simulator, duration_s, after=None) -> float:
    """Wall time (s) of Initialize + AdvanceTo(duration) and `after(simulator)`, if given (the
    work a run leaves for after the simulation: `after_run`)."""
    gc.collect()
    start = time.perf_counter()
    simulator.Initialize()
    simulator.AdvanceTo(duration_s)
    if after is not None:
        after(simulator)
    return time.perf_counter() - start


def after_run(handles):
    """What of a run of `build_diagram`'s diagram is computed from its logs after the simulation
    (the monitors' pose errors, `kernel_drake.sim.results.logged_pose_errors`), as a function of the
    simulator: timed with the simulation, so ours is not flattered by moving work out of it."""

    def after(simulator):
        context = simulator.get_context()
        logs = {name: handles.loggers[name].FindLog(context) for name in ("x", "x_desired")}
        logged_pose_errors(handles, logs["x"].sample_times(), logs["x"].data().T, logs["x_desired"].data().T)

    return after


def integrator_stats(simulator) -> dict:
    """Steps taken and derivative evaluations of the simulator's integrator."""
    integrator = simulator.get_integrator()
    return {
        "steps": int(integrator.get_num_steps_taken()),
        "derivative_evaluations": int(integrator.get_num_derivative_evaluations()),
    }


def timed_runs(make, duration_s, reps, after=None) -> dict:
    """One warm-up then `reps` timed runs of fresh simulators from `make()` (each with
    `after(simulator)`, if given, in its time); median and all (`timed_side_by_side` of one)."""
    return timed_side_by_side({"run": make}, duration_s, reps, {"run": after})["run"]


def timed_side_by_side(makes: dict, duration_s, reps, afters=None) -> dict:
    """`timed_runs` of several simulators at once, their runs interleaved (one of each in turn,
    after one warm-up each), so that a load on the machine falls on all of them alike; also the
    process CPU time of each run (`cpu_s_median`, less sensitive to other load). {label: timing}."""
    afters = afters or {}
    walls = {label: [] for label in makes}
    cpus = {label: [] for label in makes}
    for label, make in makes.items():
        advance(make(), duration_s, afters.get(label))
    simulators = {}
    for _ in range(reps):
        for label, make in makes.items():
            simulators[label] = make()
            cpu = time.process_time()
            walls[label].append(advance(simulators[label], duration_s, afters.get(label)))
            cpus[label].append(time.process_time() - cpu)
    out = {}
    for label in makes:
        median = float(np.median(walls[label]))
        out[label] = {
            "wall_s_median": median,
            "wall_s_min": float(min(walls[label])),
            "wall_s_runs": walls[label],
            "cpu_s_median": float(np.median(cpus[label])),
            "real_time_factor": duration_s / median,
            "timed_runs": reps,
            "warmup_runs": 1,
            **integrator_stats(simulators[label]),
        }
    return out


def median_build(build, reps=3):
    """(the last of `reps` results of build(), its build times: median, first, count)."""
    times, built = [], None
    for _ in range(reps):
        start = time.perf_counter()
        built = build()
        times.append(time.perf_counter() - start)
    return built, {"build_s_median": float(np.median(times)), "build_s_first": times[0], "builds": reps}


def per_call_us(fn, args_list, warmup=20) -> dict:
    """Median (and quartiles) of the wall time of fn(*args), one call per element of args_list, in µs."""
    for args in args_list[:warmup]:
        fn(*args)
    times = np.empty(len(args_list))
    clock = time.perf_counter_ns
    for i, args in enumerate(args_list):
        t0 = clock()
        fn(*args)
        times[i] = clock() - t0
    times *= 1e-3
    return {
        "median_us": float(np.median(times)),
        "p25_us": float(np.percentile(times, 25)),
        "p75_us": float(np.percentile(times, 75)),
        "calls": len(args_list),
    }


# --------------------------------------------------------------------------------------------
# Counting Python calls
# --------------------------------------------------------------------------------------------
def _system_of(filename: str):
    path = Path(filename)
    if path.resolve().parent != SYSTEMS_DIR:
        return None
    return next((system for system, module in SYSTEM_MODULES.items() if path.name == module), None)


def _by_system(stats: dict, duration_s: float) -> tuple[dict, dict]:
    """The cProfile stats of our systems' functions: ({systems, all calls, hot functions}, entry keys)."""
    systems, all_calls, hot, entry_keys = {}, 0, [], {}
    for key, (_cc, nc, tt, ct, callers) in stats.items():
        filename, line, name = key
        all_calls += nc
        system = _system_of(filename)
        if system is None:
            continue
        hot.append({"function": f"{Path(filename).name}:{line}:{name}", "ncalls": nc, "tottime_s": tt, "cumtime_s": ct})
        from_cpp = sum(v[0] for caller, v in callers.items() if caller[0] == "~")
        if from_cpp == 0:
            continue
        entry_keys[key] = system
        block = systems.setdefault(system, {"calls": 0, "methods": {}})
        block["calls"] += from_cpp
        block["methods"][f"{name}@{line}"] = from_cpp
    hot.sort(key=lambda h: -h["tottime_s"])
    per_s = {
        s: {
            "calls_per_sim_s": b["calls"] / duration_s,
            "methods_per_sim_s": {m: c / duration_s for m, c in sorted(b["methods"].items())},
        }
        for s, b in systems.items()
    }
    return {
        "systems": per_s,
        "all_python_calls_per_sim_s": all_calls / duration_s,
        "hot_functions": hot[:12],
    }, entry_keys


def profile_calls(make, duration_s, after=None) -> tuple[dict, dict]:
    """cProfile one untimed run: the Python functions Drake calls (callers are C++), by system.

    A function counts as a Drake entry point (Calc, update, derivative, cache or allocator callback)
    when a profiled caller is a built-in (cProfile file "~"): that is a C++ → Python crossing.
    Returns (calls per simulated second by system and method, hottest functions; the entry points'
    cProfile keys, for `count_per_instance`); with `after` (`after_run`), also the calls it makes
    after the simulation ("after_run_calls_per_sim_s", not in the simulation's count).
    """
    simulator = make()
    profile = cProfile.Profile()
    profile.enable()
    simulator.Initialize()
    simulator.AdvanceTo(duration_s)
    profile.disable()
    calls, keys = _by_system(pstats.Stats(profile).stats, duration_s)
    if after is not None:
        profile = cProfile.Profile()
        profile.runcall(after, simulator)
        calls["after_run_calls_per_sim_s"] = sum(v[1] for v in pstats.Stats(profile).stats.values()) / duration_s
    return calls, keys


def count_per_instance(make, duration_s, handles, entry_keys) -> dict:
    """Calls of the entry points per system instance (splits the two monitors), with sys.setprofile."""
    systems = {
        "kernel_source": [handles.source],
        "servo": handles.servo.python_parts(),
        "pushes": [handles.push],
        "force_sensor": [handles.sensor],
        **{f"monitor.{k}": [m] for k, m in handles.monitors.items()},
    }
    names = {id(part): name for name, parts in systems.items() for part in parts if part is not None}
    keys = set(entry_keys)
    counts = Counter()

    def count(frame, event, arg):
        if event == "call":
            code = frame.f_code
            if (code.co_filename, code.co_firstlineno, code.co_name) in keys:
                name = names.get(id(frame.f_locals.get("self")))
                if name is not None:
                    counts[name] += 1

    simulator = make()
    sys.setprofile(count)
    try:
        simulator.Initialize()
        simulator.AdvanceTo(duration_s)
    finally:
        sys.setprofile(None)
    return {name: counts[name] / duration_s for name in sorted(counts)}


# --------------------------------------------------------------------------------------------
# Where the wall time goes: timers around the entry points Drake calls
# --------------------------------------------------------------------------------------------
def timed_call(function, label, totals: dict):
    """function, adding its wall time and calls to totals[label] (a row of its own)."""
    clock = time.perf_counter_ns

    def wrapper(*args):
        start = clock()
        try:
            return function(*args)
        finally:
            entry = totals.setdefault(label, [0, 0])
            entry[0] += clock() - start
            entry[1] += 1

    return wrapper


@contextlib.contextmanager
def timers_on_entry_points(totals: dict):
    """Patch every method of ENTRY_POINTS with an exclusive wall-clock timer: totals[label] =
    [ns, calls], label "system.method"; the classes are restored on exit."""
    clock = time.perf_counter_ns
    stack, patched = [], []

    def timed(function, label):
        def wrapper(*args, **kwargs):
            start = clock()
            stack.append(0)
            try:
                return function(*args, **kwargs)
            finally:
                inner = stack.pop()
                elapsed = clock() - start
                entry = totals.setdefault(label, [0, 0])
                entry[0] += elapsed - inner
                entry[1] += 1
                if stack:
                    stack[-1] += elapsed

        return wrapper

    for system, (cls, methods) in ENTRY_POINTS.items():
        for name in methods:
            if getattr(cls, name, None) is None:
                continue  # not (or no longer) a method of this class
            patched.append((cls, name, cls.__dict__.get(name)))
            setattr(cls, name, timed(getattr(cls, name), f"{system}.{name}"))
    try:
        yield
    finally:
        for cls, name, original in reversed(patched):
            if original is None:
                delattr(cls, name)
            else:
                setattr(cls, name, original)


def entry_point_wall_times(scenario: Scenario) -> dict:
    """One run (after a warm-up) with a wall-clock timer around every entry point Drake calls,
    and around the work left for after the run (`after_run`, in the wall time).

    Times are exclusive: an entry point nested in another (the servo's Eval of x_desired runs the
    source's calc) is counted once, in its own row; C++ work an entry point triggers (the
    reaction forces the sensor reads, the kinematics of a scratch context) is in its row. The rest
    of the wall time is Drake's C++ (plant, integrator, events, loggers). The timers add ~0.3 µs
    per call. The classes are patched for this run only, before the diagram is built (events bind
    their methods at construction).
    """
    totals = {}
    with timers_on_entry_points(totals):
        diagram, handles = build_diagram(scenario)
        after = timed_call(after_run(handles), "after the run: the monitors' pose errors from the logs", totals)
        advance(make_simulator(scenario, diagram, handles), scenario.duration_s, after)  # warm-up
        totals.clear()
        wall = advance(make_simulator(scenario, diagram, handles), scenario.duration_s, after)
    T = scenario.duration_s
    rows = [
        {
            "entry_point": label,
            "calls_per_sim_s": calls / T,
            "us_per_call": ns / calls * 1e-3,
            "s_per_run": ns * 1e-9,
            "fraction_of_wall": ns * 1e-9 / wall,
        }
        for label, (ns, calls) in sorted(totals.items(), key=lambda kv: -kv[1][0])
    ]
    python_s = sum(r["s_per_run"] for r in rows)
    return {
        "scenario": scenario.name,
        "duration_s": T,
        "wall_s": wall,
        "rows": rows,
        "in_entry_points_s": python_s,
        "rest_s": wall - python_s,
    }
