"""Benchmark the full diagram against an all-C++ Drake diagram doing the same physical job, in one run.

Writes benchmark.json and benchmark.md into --out (default out/benchmark/):

1. every paper scenario (kernel_drake.paper.EXPERIMENTS): build time, median simulation wall time
   (one warm-up, then 5 timed runs; 2 with --quick), real-time factor, integrator steps and
   derivative evaluations, and the Python calls per simulated second of each of our Python systems
   (counted with cProfile in a separate, untimed run; the two monitors split by instance);
2. beside each, a reference diagram of Drake C++ systems: the same plant (kernel_drake.arm.add_arm),
   PidController (kp = Ī·ω², kd = Ī·2ζω from ServoGains.from_rule) + InverseDynamics gravity
   compensation summed by an Adder, a ZeroOrderHold at the servo period on the torque, tracking our
   run's logged x_desired from a TrajectorySource (first-order hold), same integrator, same start;
   the push comes from our Python PushSource (Drake has no C++ time-varying spatial-force source),
   so the reference is also timed without the push (pure C++), a third time with a C++
   ZeroOrderHold sampling the plant's reaction forces at the sensor period (the physics a force
   sensor needs, without Python) and a fourth time with our Python ForceSensorModel in it (the
   least a diagram keeping that sensor costs); ours / reference per scenario; and, for two
   scenarios, where our wall time goes, by entry point (entry_point_wall_times);
3. the cost of one kernel update from Python (Jacobian + 6×6 solve), the Jacobian alone, and the
   SVD/eigen-based sensibility() for contrast, in µs over random configurations;
4. the end-to-end wall time of `python scripts/reproduce_paper.py --out <tmp>` (a subprocess);
5. how the cost grows with the re-anchoring rate (frontal push; period 1, 0.1, 0.01, 0.001 s;
   planned and measured anchors) and with the number of joints n (procedural serial arms of 7, 8,
   9, 12 joints: kernel update µs and a 1 s scenario), with fits;
6. accuracy beside speed: the frontal push under our default integrator, explicit Euler and RK3
   (fixed 1 ms) against RK5 at accuracy 1e-10.

--quick finishes in about a minute (2 timed runs instead of 5, one instead of 3 in the scaling
runs, fewer random configurations); the full run takes about 1.5 minutes on two idle cores. Nothing
else should run on the machine meanwhile: timings are wall times (benchmark.md gives the load).
"""

import argparse
import copy
import cProfile
import gc
import importlib.metadata
import json
import math
import os
import platform
import pstats
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator, SimulatorConfig
from pydrake.systems.controllers import InverseDynamics, PidController
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Adder, LogVectorOutput, TrajectorySource, ZeroOrderHold
from pydrake.trajectories import PiecewisePolynomial

from kernel_drake import paper
from kernel_drake.arm import add_arm, load_arm
from kernel_drake.cli import run_guarded
from kernel_drake.diagram import build_diagram, make_simulator, run_built
from kernel_drake.force_sensor import ForceSensorModel
from kernel_drake.kernel_source import KernelTrajectorySource
from kernel_drake.monitor import OrientationErrorMonitor
from kernel_drake.pushes import PushSource
from kernel_drake.results import write_atomically, write_json
from kernel_drake.scenario import (ArmConfig, KernelConfig, PushConfig, Scenario, load_scenario,
                                   validate)
from kernel_drake.sensibility import (KernelSolver, SingularConfigurationError, jacobian, kernel_direction_from_jacobian,
                                      sensibility)
from kernel_drake.servo import ServoGains, ServoWithCorrections_

ROOT = Path(__file__).resolve().parent.parent
PACKAGE_DIR = ROOT / "kernel_drake"
# Module of each of our Python systems (cProfile groups its functions by file).
SYSTEM_MODULES = {
    "kernel_source": "kernel_source.py",
    "servo": "servo.py",
    "force_sensor": "force_sensor.py",
    "pushes": "pushes.py",
    "monitor": "monitor.py",
}
PERIODS_S = (1.0, 0.1, 0.01, 0.001)
WHERE_TIME_GOES = ("paper_single_kernel", "paper_frontal_push")  # scenarios with an entry-point breakdown
ANCHORS = ("planned", "measured")
JOINT_COUNTS = (7, 8, 9, 12)
REFERENCE_INTEGRATOR = SimulatorConfig(integration_scheme="runge_kutta5", max_step_size=0.001, accuracy=1e-10)


# --------------------------------------------------------------------------------------------
# Timing helpers
# --------------------------------------------------------------------------------------------
def _advance(simulator, duration_s) -> float:
    """Wall time (s) of Initialize + AdvanceTo(duration): the simulation, nothing else."""
    gc.collect()
    start = time.perf_counter()
    simulator.Initialize()
    simulator.AdvanceTo(duration_s)
    return time.perf_counter() - start


def _integrator_stats(simulator) -> dict:
    integrator = simulator.get_integrator()
    return {"steps": int(integrator.get_num_steps_taken()),
            "derivative_evaluations": int(integrator.get_num_derivative_evaluations())}


def _timed_runs(make, duration_s, reps) -> dict:
    """One warm-up then `reps` timed runs of fresh simulators from `make()`; median and all."""
    simulator = make()
    _advance(simulator, duration_s)
    walls = []
    for _ in range(reps):
        simulator = make()
        walls.append(_advance(simulator, duration_s))
    median = float(np.median(walls))
    return {"wall_s_median": median, "wall_s_min": float(min(walls)), "wall_s_runs": walls,
            "real_time_factor": duration_s / median,
            "timed_runs": reps, "warmup_runs": 1, **_integrator_stats(simulator)}


def _median_build(build, reps=3):
    times, built = [], None
    for _ in range(reps):
        start = time.perf_counter()
        built = build()
        times.append(time.perf_counter() - start)
    return built, {"build_s_median": float(np.median(times)), "build_s_first": times[0], "builds": reps}


def _per_call_us(fn, args_list, warmup=20) -> dict:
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
    return {"median_us": float(np.median(times)), "p25_us": float(np.percentile(times, 25)),
            "p75_us": float(np.percentile(times, 75)), "calls": len(args_list)}


# --------------------------------------------------------------------------------------------
# Counting Python calls
# --------------------------------------------------------------------------------------------
def _system_of(filename: str):
    path = Path(filename)
    if path.parent != PACKAGE_DIR:
        return None
    for system, module in SYSTEM_MODULES.items():
        if path.name == module:
            return system
    return None


def _profile_calls(make, duration_s) -> dict:
    """cProfile one untimed run: the Python functions Drake calls (callers are C++), by system.

    A function counts as a Drake entry point (Calc, update, derivative, cache or allocator callback)
    when a profiled caller is a built-in (cProfile file "~"): that is a C++ → Python crossing.
    """
    simulator = make()
    profile = cProfile.Profile()
    profile.enable()
    simulator.Initialize()
    simulator.AdvanceTo(duration_s)
    profile.disable()
    stats = pstats.Stats(profile).stats
    systems, all_calls, hot = {}, 0, []
    entry_keys = {}
    for key, (cc, nc, tt, ct, callers) in stats.items():
        filename, line, name = key
        all_calls += nc
        system = _system_of(filename)
        if system is None:
            continue
        hot.append({"function": f"{Path(filename).name}:{line}:{name}", "ncalls": nc,
                    "tottime_s": tt, "cumtime_s": ct})
        from_cpp = sum(v[0] for caller, v in callers.items() if caller[0] == "~")
        if from_cpp == 0:
            continue
        entry_keys[key] = system
        block = systems.setdefault(system, {"calls": 0, "methods": {}})
        block["calls"] += from_cpp
        block["methods"][f"{name}@{line}"] = from_cpp
    hot.sort(key=lambda h: -h["tottime_s"])
    per_s = {s: {"calls_per_sim_s": b["calls"] / duration_s,
                 "methods_per_sim_s": {m: c / duration_s for m, c in sorted(b["methods"].items())}}
             for s, b in systems.items()}
    return {"systems": per_s, "all_python_calls_per_sim_s": all_calls / duration_s,
            "hot_functions": hot[:12], "_entry_keys": entry_keys}


def _count_per_instance(make, duration_s, handles, entry_keys) -> dict:
    """Calls of the entry points per system instance (splits the two monitors), with sys.setprofile."""
    names = {id(handles.source): "kernel_source", id(handles.servo): "servo", id(handles.push): "pushes"}
    if handles.sensor is not None:
        names[id(handles.sensor)] = "force_sensor"
    for kind, monitor in handles.monitors.items():
        names[id(monitor)] = f"monitor.{kind}"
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
# The all-C++ reference diagram
# --------------------------------------------------------------------------------------------
def desired_trajectory(run) -> PiecewisePolynomial:
    """x_desired of one of our runs as a first-order hold over its log times."""
    samples = np.hstack([run.q_d_rad, run.v_d_rad_per_s]).T
    return PiecewisePolynomial.FirstOrderHold(run.t_s, samples)


def build_reference(scenario: Scenario, trajectory: PiecewisePolynomial, *, push: bool = True,
                    sensor: str | None = None):
    """The same physical job as build_diagram(scenario), from Drake's C++ systems (and PushSource).

        TrajectorySource(x_d) --> PidController --+
        plant state ------------> PidController   +--> Adder --> ZeroOrderHold(servo period) --> plant
        plant state --> InverseDynamics(kGravityCompensation) --+

    PidController (kp = Ī·K1, ki = 0, kd = Ī·K2, exactly the servo's PD in N·m units) plus gravity
    compensation is our servo's law without eq. (7)'s corrections and without the sensor's force
    feedforward, for which Drake has no C++ system. InverseDynamicsController would compute
    M(q)(q̈_d + kp e + kd ė) + C(q, v)v − τ_g: a full inverse dynamics every evaluation, a
    different (coupled, state-dependent) gain, so not the same job.

    With `sensor="cpp"`, a ZeroOrderHold of the plant's reaction forces at the sensor period (an
    abstract-valued C++ hold) also samples the physics our ForceSensorModel reads: one forward and
    inverse dynamics pass per sample, what a sensor costs without Python. With `sensor="python"`,
    our ForceSensorModel itself reads them (its reading feeds nothing): the least any diagram with
    our Python sensor costs. Returns (diagram, info).
    """
    builder = DiagramBuilder()
    arm = add_arm(builder=builder, model_path=scenario.arm.model or None, tool_frame=scenario.arm.tool_frame,
                  base_frame=scenario.arm.base_frame or None)
    plant, n = arm.plant, arm.n
    if not np.array_equal(plant.MakeActuationMatrix(), np.eye(n)):
        raise RuntimeError("the reference assumes one actuator per joint, in joint order")
    q0 = np.asarray(scenario.arm.q0_rad, float)
    v = scenario.servo
    gains = ServoGains.from_rule(arm, q0, bandwidth_rad_per_s=v.bandwidth_rad_per_s, damping_ratio=v.damping_ratio,
                                 correction_gain=v.correction_gain, m1_per_s2=v.m1_per_s2, m2_per_s=v.m2_per_s,
                                 m3=v.m3)
    kp, kd = gains.inertia * gains.K1, gains.inertia * gains.K2
    state = plant.get_state_output_port()
    pid = builder.AddNamedSystem("reference.pid", PidController(kp, np.zeros(n), kd))
    gravity = builder.AddNamedSystem("reference.gravity", InverseDynamics(
        plant, InverseDynamics.InverseDynamicsMode.kGravityCompensation))
    total = builder.AddNamedSystem("reference.tau", Adder(2, n))
    source = builder.AddNamedSystem("reference.x_desired", TrajectorySource(trajectory))
    builder.Connect(state, pid.get_input_port_estimated_state())
    builder.Connect(source.get_output_port(), pid.get_input_port_desired_state())
    builder.Connect(state, gravity.get_input_port_estimated_state())
    builder.Connect(pid.get_output_port_control(), total.get_input_port(0))
    builder.Connect(gravity.get_output_port_generalized_force(), total.get_input_port(1))
    if v.period_s > 0:
        hold = builder.AddNamedSystem("reference.zoh", ZeroOrderHold(v.period_s, n))
        builder.Connect(total.get_output_port(), hold.get_input_port())
        builder.Connect(hold.get_output_port(), plant.get_actuation_input_port())
    else:
        builder.Connect(total.get_output_port(), plant.get_actuation_input_port())
    if push and scenario.pushes:
        pushes = builder.AddNamedSystem("pushes", PushSource(arm, scenario.pushes))
        builder.Connect(pushes.GetOutputPort("spatial_forces"), plant.get_applied_spatial_force_input_port())
    if sensor == "cpp":
        reactions = AbstractValue.Make([SpatialForce()] * plant.num_joints())
        hold = builder.AddNamedSystem("reference.sensor", ZeroOrderHold(scenario.sensor.period_s, reactions))
        builder.Connect(plant.get_reaction_forces_output_port(), hold.get_input_port())
    elif sensor == "python":
        c = scenario.sensor
        model = builder.AddNamedSystem("force_sensor", ForceSensorModel(
            arm, period_s=c.period_s, cutoff_hz=c.cutoff_hz, tare=c.tare, bias=c.bias, range_=c.range))
        builder.Connect(plant.get_reaction_forces_output_port(), model.GetInputPort("reaction_forces"))
        builder.Connect(state, model.GetInputPort("x_measured"))
    logger = LogVectorOutput(state, builder, publish_period=scenario.log_period_s)
    diagram = builder.Build()
    diagram.set_name("reference")
    return diagram, {"arm": arm, "q0": q0, "logger": logger, "kp": kp, "kd": kd}


def make_reference_simulator(scenario, diagram, info):
    simulator = Simulator(diagram)
    ApplySimulatorConfig(scenario.simulator, simulator)
    plant = info["arm"].plant
    plant.SetPositions(plant.GetMyMutableContextFromRoot(simulator.get_mutable_context()), info["q0"])
    return simulator


# --------------------------------------------------------------------------------------------
# Where our wall time goes: timers around the entry points Drake calls
# --------------------------------------------------------------------------------------------
def _entry_points() -> dict:
    """Each of our systems: its class and the methods Drake calls (events, derivatives, outputs)."""
    return {"servo": (ServoWithCorrections_[float], ("_sample", "DoCalcTimeDerivatives")),
            "force_sensor": (ForceSensorModel, ("_sample",)),
            "kernel_source": (KernelTrajectorySource, ("_calc_x_desired", "_reanchor")),
            "monitor": (OrientationErrorMonitor, ("_calc_pose_error",)),
            "pushes": (PushSource, ("_calc_spatial_forces", "_calc_force_W"))}


def entry_point_wall_times(scenario: Scenario) -> dict:
    """One run (after a warm-up) with a wall-clock timer around every entry point Drake calls.

    Times are exclusive: an entry point nested in another (the servo's Eval of x_desired runs the
    source's calc) is counted once, in its own row; C++ work an entry point triggers (the
    reaction forces the sensor reads, the kinematics of a scratch context) is in its row. The rest
    of the wall time is Drake's C++ (plant, integrator, events, loggers). The timers add ~0.3 µs
    per call. The classes are patched for this run only, before the diagram is built (events bind
    their methods at construction).
    """
    clock = time.perf_counter_ns
    totals, stack, patched = {}, [], []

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

    for system, (cls, methods) in _entry_points().items():
        for name in methods:
            patched.append((cls, name, cls.__dict__.get(name)))
            setattr(cls, name, timed(getattr(cls, name), f"{system}.{name}"))
    try:
        diagram, handles = build_diagram(scenario)
        _advance(make_simulator(scenario, diagram, handles), scenario.duration_s)  # warm-up
        totals.clear()
        wall = _advance(make_simulator(scenario, diagram, handles), scenario.duration_s)
    finally:
        for cls, name, original in reversed(patched):
            if original is None:
                delattr(cls, name)
            else:
                setattr(cls, name, original)
    T = scenario.duration_s
    rows = [{"entry_point": label, "calls_per_sim_s": calls / T, "us_per_call": ns / calls * 1e-3,
             "s_per_run": ns * 1e-9, "fraction_of_wall": ns * 1e-9 / wall}
            for label, (ns, calls) in sorted(totals.items(), key=lambda kv: -kv[1][0])]
    python_s = sum(r["s_per_run"] for r in rows)
    return {"scenario": scenario.name, "duration_s": T, "wall_s": wall, "rows": rows,
            "in_entry_points_s": python_s, "rest_s": wall - python_s}


# --------------------------------------------------------------------------------------------
# 1 + 2: the paper scenarios, ours and the reference
# --------------------------------------------------------------------------------------------
def bench_paper_scenarios(*, reps, log) -> list:
    rows = []
    for name in paper.EXPERIMENTS:
        scenario = load_scenario(paper.scenario_path(name))
        T = scenario.duration_s
        (diagram, handles), build = _median_build(lambda: build_diagram(scenario, source=name))
        make = lambda: make_simulator(scenario, diagram, handles)  # noqa: E731
        run = run_built(scenario, diagram, handles)  # untimed: gives x_desired for the reference
        ours = _timed_runs(make, T, reps)
        profile = _profile_calls(make, T)
        per_instance = _count_per_instance(make, T, handles, profile.pop("_entry_keys"))

        where = entry_point_wall_times(scenario) if name in WHERE_TIME_GOES else None
        trajectory = desired_trajectory(run)
        reference = {}
        for label, push, sensor in (("reference_push", True, None), ("reference_no_push", False, None),
                                    ("reference_sensor", True, "cpp"), ("reference_python_sensor", True, "python")):
            (ref_diagram, info), ref_build = _median_build(
                lambda: build_reference(scenario, trajectory, push=push, sensor=sensor))
            make_ref = lambda: make_reference_simulator(scenario, ref_diagram, info)  # noqa: E731
            timing = _timed_runs(make_ref, T, reps)
            simulator = make_ref()
            _advance(simulator, T)
            q_ref = info["logger"].FindLog(simulator.get_context()).data()[: info["arm"].n].T
            timing.update(ref_build)
            timing["max_abs_q_minus_ours_rad"] = float(np.abs(q_ref - run.q_rad).max())
            if label == "reference_push":
                ref_profile = _profile_calls(make_ref, T)
                ref_profile.pop("_entry_keys")
                timing["python_calls_per_sim_s"] = {s: b["calls_per_sim_s"] for s, b in ref_profile["systems"].items()}
            reference[label] = timing
        row = {
            "scenario": name, "duration_s": T, "pushes": len(scenario.pushes), "loggers": len(handles.loggers),
            "kernel_period_s": scenario.kernel.period_s, "anchor": scenario.kernel.anchor,
            "integrator": _integrator_text(scenario.simulator),
            "build": build, "ours": ours, "where_time_goes": where,
            "python_calls": {**profile, "per_instance_calls_per_sim_s": per_instance},
            **reference,
            "ours_over_reference_push": ours["wall_s_median"] / reference["reference_push"]["wall_s_median"],
            "ours_over_reference_no_push": ours["wall_s_median"] / reference["reference_no_push"]["wall_s_median"],
            "ours_over_reference_push_min": ours["wall_s_min"] / reference["reference_push"]["wall_s_min"],
            "ours_over_reference_sensor": ours["wall_s_median"] / reference["reference_sensor"]["wall_s_median"],
            "ours_over_reference_sensor_min": ours["wall_s_min"] / reference["reference_sensor"]["wall_s_min"],
            "python_sensor_over_reference_push": (reference["reference_python_sensor"]["wall_s_median"]
                                                  / reference["reference_push"]["wall_s_median"]),
            "ours_over_reference_no_push_min": ours["wall_s_min"] / reference["reference_no_push"]["wall_s_min"],
        }
        rows.append(row)
        log(f"  {name}: ours {ours['wall_s_median']:.3f} s (RTF {ours['real_time_factor']:.1f}), "
            f"reference {reference['reference_push']['wall_s_median']:.3f} s with the push, "
            f"{reference['reference_no_push']['wall_s_median']:.3f} s without, "
            f"{reference['reference_sensor']['wall_s_median']:.3f} s with the push and sampled reaction forces, "
            f"{reference['reference_python_sensor']['wall_s_median']:.3f} s with the push and our Python sensor; "
            f"ours/ref {row['ours_over_reference_push']:.1f}× / {row['ours_over_reference_no_push']:.1f}× / "
            f"{row['ours_over_reference_sensor']:.1f}×")
    return rows


def _integrator_text(config) -> str:
    if config.use_error_control:
        return f"{config.integration_scheme}, max step {config.max_step_size:g} s, accuracy {config.accuracy:g}"
    return f"{config.integration_scheme}, fixed step {config.max_step_size:g} s"


# --------------------------------------------------------------------------------------------
# 3: one kernel update
# --------------------------------------------------------------------------------------------
def random_configurations(arm, count, rng, *, fraction=0.9):
    lo, hi = arm.q_lower_rad, arm.q_upper_rad
    mid, half = (lo + hi) / 2, (hi - lo) / 2 * fraction
    return mid + half * rng.uniform(-1.0, 1.0, size=(count, arm.n))


def _safe_kernel_update(arm, q, solver):
    """One kernel update as KernelTrajectorySource does it: the Jacobian and one LU solve."""
    try:
        return solver(jacobian(arm, q))
    except SingularConfigurationError:
        return None


def _safe_checked_update(arm, q, independent):
    try:
        return kernel_direction_from_jacobian(jacobian(arm, q), independent)
    except SingularConfigurationError:
        return None


def kernel_update_costs(arm, independent, *, count, seed=0, with_contrast=True) -> dict:
    """µs per call over `count` random configurations: the kernel update and its parts."""
    rng = np.random.default_rng(seed)
    qs = random_configurations(arm, count, rng)
    solver = KernelSolver(arm.n, independent)
    out = {"configurations": count, "n": arm.n,
           "kernel_update": _per_call_us(_safe_kernel_update, [(arm, q, solver) for q in qs]),
           "checked_kernel_update": _per_call_us(_safe_checked_update, [(arm, q, independent) for q in qs])}
    if with_contrast:
        Js = [(jacobian(arm, q), independent) for q in qs]
        out["jacobian"] = _per_call_us(jacobian, [(arm, q) for q in qs])
        out["solve_given_jacobian"] = _per_call_us(_safe_solve, Js)
        out["sensibility_svd_eigen"] = _per_call_us(sensibility, [(arm, q) for q in qs])
        # What one re-anchoring of KernelTrajectorySource computes: the Jacobian, its SVD for σ_min,
        # the solve, the continuity and velocity-limit checks (a private method, timed as is).
        source = KernelTrajectorySource(arm, q0=qs[_first_regular(arm, qs, independent)], independent=independent,
                                        rate_rad_per_s=[0.1] * len(independent))
        direction = getattr(source, "_direction", None)
        if direction is not None:
            out["source_direction"] = _per_call_us(direction, [(q, None) for q in qs])
    return out


def _safe_solve(J, independent):
    try:
        return kernel_direction_from_jacobian(J, independent)
    except SingularConfigurationError:
        return None


def _first_regular(arm, qs, independent):
    for i, q in enumerate(qs):
        if _safe_checked_update(arm, q, independent) is not None and sensibility(arm, q).sigma_min > 0.05:
            return i
    raise RuntimeError("no regular configuration among the samples")


# --------------------------------------------------------------------------------------------
# 4: reproduce_paper end to end
# --------------------------------------------------------------------------------------------
def bench_reproduce_paper(log) -> dict:
    with tempfile.TemporaryDirectory(prefix="bench_reproduce_") as tmp:
        command = [sys.executable, str(ROOT / "scripts" / "reproduce_paper.py"), "--out", tmp]
        start = time.perf_counter()
        result = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=1800)
        wall = time.perf_counter() - start
        inner = None
        summary = Path(tmp) / "summary.json"
        if summary.is_file():
            inner = json.loads(summary.read_text()).get("wall_time_s")
    if result.returncode != 0:
        log(result.stderr[-2000:])
    return {"command": "python scripts/reproduce_paper.py --out <tmp>", "returncode": result.returncode,
            "wall_s": wall, "script_reported_s": inner,
            "startup_and_imports_s": None if inner is None else wall - inner}


# --------------------------------------------------------------------------------------------
# 5: scaling with the re-anchoring rate and with n
# --------------------------------------------------------------------------------------------
def _linear_fit(x, y) -> dict:
    x, y = np.asarray(x, float), np.asarray(y, float)
    slope, intercept = np.polyfit(x, y, 1)
    fitted = slope * x + intercept
    ss_res, ss_tot = float(((y - fitted) ** 2).sum()), float(((y - y.mean()) ** 2).sum())
    return {"slope": float(slope), "intercept": float(intercept),
            "r2": 1.0 - ss_res / ss_tot if ss_tot > 0 else 1.0,
            "max_relative_residual": float(np.max(np.abs(y - fitted) / y))}


def _power_fit(x, y) -> dict:
    exponent, log_c = np.polyfit(np.log(np.asarray(x, float)), np.log(np.asarray(y, float)), 1)
    return {"exponent": float(exponent), "coefficient": float(math.exp(log_c))}


def bench_reanchoring(*, reps, log) -> dict:
    base = load_scenario(paper.scenario_path("paper_frontal_push"))
    rows = []
    for anchor in ANCHORS:
        for period in PERIODS_S:
            scenario = copy.deepcopy(base)
            scenario.kernel.period_s = period
            scenario.kernel.anchor = anchor
            validate(scenario, source="benchmark")
            T = scenario.duration_s
            diagram, handles = build_diagram(scenario, source="benchmark")
            run = run_built(scenario, diagram, handles)  # also the warm-up
            walls = []
            for _ in range(reps):
                simulator = make_simulator(scenario, diagram, handles)
                walls.append(_advance(simulator, T))
            events = sum(1 for k in range(1, int(T / period) + 2) if k * period < T - 1e-9)
            summary = run.summary()
            steps = simulator.get_integrator().get_num_steps_taken()
            extra = steps - int(round(T / scenario.servo.period_s)) if scenario.servo.period_s > 0 else None
            rows.append({"anchor": anchor, "period_s": period, "reanchoring_events": events, "extra_steps": extra,
                         "anchors": int(run.anchor_count[-1]), "final_status": summary["kernel"]["status"],
                         "wall_s_median": float(np.median(walls)), "wall_s_min": float(min(walls)),
                         "wall_s_runs": walls, "timed_runs": reps,
                         "max_measured_orientation_error_rad": summary["measured"]["orientation_error_rad"]["max"],
                         **_integrator_stats(simulator)})
            log(f"  re-anchoring {anchor:8s} every {period:g} s: {rows[-1]['anchors']} anchors, "
                f"{rows[-1]['wall_s_median']:.3f} s")
    fits = {}
    for anchor in ANCHORS:
        sub = [r for r in rows if r["anchor"] == anchor]
        # Fitted on the fastest run of each point: the one least disturbed by other load on the machine.
        fit = _linear_fit([r["reanchoring_events"] for r in sub], [r["wall_s_min"] for r in sub])
        fit["us_per_reanchoring"] = fit["slope"] * 1e6
        fit["linear"] = bool(fit["r2"] >= 0.99)
        fits[anchor] = fit
    return {"scenario": "paper_frontal_push", "rows": rows, "fits": fits}


def serial_arm_urdf(n: int) -> str:
    """A plausible serial revolute arm of n joints (n ≥ 7), in the style of models/vs6354b_7dof.urdf.

    Joint 1 turns about z at the base of a vertical column; joints 2..n cycle through the axes
    y (pitch), x (roll), z (yaw) of links that extend along +x; link lengths fall from 0.25 m to
    0.1 m (the last one, to the tool point), masses from 5 kg to 0.3 kg toward the tip (solid
    cylinders). An `ft_sensor` weld sits before the last joint (its child body carries the last
    joint's stator), a `tool` frame at the tip. Drives: rotor inertia and gear ratio (reflected
    inertia r·N²) as the paper arm's. Effort limits: 2.5× the worst-case gravity torque, ≥ 5 N·m.
    """
    axes = ["0 0 1"] + [("0 1 0", "1 0 0", "0 0 1")[(i - 1) % 3] for i in range(1, n)]
    lengths = [0.1] + list(np.linspace(0.25, 0.1, n - 1))
    masses = [max(0.3, 5.0 * 0.72**i) for i in range(n)]
    radii = [max(0.02, 0.06 * 0.88**i) for i in range(n)]
    sensor_mass = 0.4
    # Worst-case static gravity torque at joint i: every outboard mass at full outstretch.
    reach = np.cumsum(lengths)
    effort = []
    for i in range(n):
        torque = 0.0
        for k in range(i, n):
            arm_k = (reach[k] - lengths[k] / 2) - (reach[i - 1] if i > 0 else 0.0)
            torque += masses[k] * 9.81 * max(arm_k, 0.0)
        torque += sensor_mass * 9.81 * max(reach[n - 2] - (reach[i - 1] if i > 0 else 0.0), 0.0)
        effort.append(max(5.0, round(2.5 * torque, 1)))

    def cylinder(m, r, L, along):
        axial, transverse = m * r * r / 2, m * (3 * r * r + L * L) / 12
        ixx, iyy, izz = (axial, transverse, transverse) if along == "x" else (transverse, transverse, axial)
        origin = f"{L / 2:.4f} 0 0" if along == "x" else f"0 0 {L / 2:.4f}"
        return (f'    <inertial>\n      <origin xyz="{origin}"/>\n      <mass value="{m:.4f}"/>\n'
                f'      <inertia ixx="{ixx:.6g}" ixy="0" ixz="0" iyy="{iyy:.6g}" iyz="0" izz="{izz:.6g}"/>\n'
                f'    </inertial>\n    <visual>\n      <origin xyz="{origin}" rpy="{"0 1.5707963 0" if along == "x" else "0 0 0"}"/>\n'
                f'      <geometry><cylinder radius="{r:.4f}" length="{L:.4f}"/></geometry>\n    </visual>\n')

    parts = [f'<?xml version="1.0"?>\n<!-- A procedural {n}-joint serial arm for scripts/benchmark.py. -->\n'
             f'<robot name="serial_{n}dof" xmlns:drake="http://drake.mit.edu">\n',
             '  <link name="base_link">\n' + cylinder(10.0, 0.07, 0.08, "z") + '  </link>\n']
    for i in range(n):
        parts.append(f'  <link name="link{i + 1}">\n' + cylinder(masses[i], radii[i], lengths[i], "z" if i == 0 else "x")
                     + '  </link>\n')
    parts.append('  <link name="ft_sensor_link">\n' + cylinder(sensor_mass, 0.03, 0.04, "z") + '  </link>\n')
    for i in range(n):
        parent = "base_link" if i == 0 else ("ft_sensor_link" if i == n - 1 else f"link{i}")
        if i == 0:
            origin = "0 0 0"
        elif i == 1:
            origin = f"0 0 {lengths[0]:.4f}"
        elif i == n - 1:
            origin = "0 0 0"  # at the sensor, which sits at the end of link n-1
        else:
            origin = f"{lengths[i - 1]:.4f} 0 0"
        base_joint = i < 3
        parts.append(
            f'  <joint name="joint{i + 1}" type="revolute">\n    <parent link="{parent}"/><child link="link{i + 1}"/>\n'
            f'    <origin xyz="{origin}"/><axis xyz="{axes[i]}"/>\n'
            f'    <limit lower="-2.9" upper="2.9" effort="{effort[i]:g}" velocity="{3.7 if base_joint else 6.0}"/>\n'
            f'    <dynamics damping="{1.0 if base_joint else 0.2}"/>\n  </joint>\n')
        if i == n - 2:
            parts.append(f'  <joint name="ft_sensor" type="fixed">\n    <parent link="link{n - 1}"/>'
                         f'<child link="ft_sensor_link"/>\n    <origin xyz="{lengths[n - 2]:.4f} 0 0"/>\n  </joint>\n')
    parts.append(f'  <frame name="tool" link="link{n}" xyz="{lengths[-1]:.4f} 0 0" rpy="0 0 0"/>\n')
    for i in range(n):
        rotor, ratio = (2.6e-5, 120) if i < 2 else ((6.6e-6, 100) if i < 3 else (4.0e-6, 100))
        parts.append(
            f'  <transmission name="drive{i + 1}">\n    <type>transmission_interface/SimpleTransmission</type>\n'
            f'    <joint name="joint{i + 1}"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>\n'
            f'    <actuator name="motor{i + 1}"><drake:rotor_inertia value="{rotor:g}"/>'
            f'<drake:gear_ratio value="{ratio}"/></actuator>\n  </transmission>\n')
    parts.append('</robot>\n')
    return "".join(parts)


def _kernel_rollout_ok(arm, q, independent, rates, *, duration_s, period_s, margin_rad=0.1,
                       max_rate_rad_per_s=0.3) -> bool:
    """Would the planned kernel trajectory from q keep moving for duration_s (re-anchored every
    period_s)? The source's hold rules, with margin: σ_min ≥ 0.05, no turning point, positions
    `margin_rad` inside their limits; and every joint rate ≤ max_rate_rad_per_s (3× the independent
    joints' 0.1 rad/s), so the servo's start transient (a step of q̇_d) stays far from the torque limits."""
    D_previous = None
    lo, hi = arm.q_lower_rad + margin_rad, arm.q_upper_rad - margin_rad
    for _ in range(int(round(duration_s / period_s)) + 1):
        J = jacobian(arm, q)
        if np.linalg.svd(J, compute_uv=False)[5] < 0.05:
            return False
        try:
            D = kernel_direction_from_jacobian(J, independent)
        except SingularConfigurationError:
            return False
        if D_previous is not None and np.any(np.einsum("ij,ij->j", D, D_previous) <= 0.0):
            return False
        qdot = D @ rates
        if np.any(np.abs(qdot) > max_rate_rad_per_s):
            return False
        q = q + period_s * qdot
        if np.any(q < lo) or np.any(q > hi):
            return False
        D_previous = D
    return True


def choose_start(arm, independent, rates, *, samples, duration_s, period_s, seed=0):
    """Random search for the start maximizing σ_min (kernel_drake.sensibility) among the
    configurations whose kernel trajectory keeps moving for the whole scenario."""
    rng = np.random.default_rng(seed)
    candidates = random_configurations(arm, samples, rng, fraction=0.7)
    sigmas = np.array([sensibility(arm, q).sigma_min for q in candidates])
    for i in np.argsort(-sigmas):
        if _kernel_rollout_ok(arm, candidates[i], independent, rates, duration_s=duration_s, period_s=period_s):
            return candidates[i], float(sigmas[i])
    raise RuntimeError(f"no regular start found for the {arm.n}-joint arm")


def bench_joint_counts(*, reps, configurations, start_samples, log) -> dict:
    rows = []
    with tempfile.TemporaryDirectory(prefix="bench_arms_") as tmp:
        for n in JOINT_COUNTS:
            path = Path(tmp) / f"serial_{n}dof.urdf"
            path.write_text(serial_arm_urdf(n))
            arm = load_arm(path)
            independent = list(range(6, n))
            rates = np.full(n - 6, 0.1)
            q0, sigma = choose_start(arm, independent, rates, samples=start_samples, duration_s=1.0, period_s=0.1)
            cost = kernel_update_costs(arm, independent, count=configurations, with_contrast=False)
            scenario = Scenario(
                name=f"serial_{n}dof", duration_s=1.0,
                arm=ArmConfig(model=str(path), q0_rad=q0.tolist()),
                kernel=KernelConfig(independent_joints=[arm.joint_names[j] for j in independent],
                                    rate_rad_per_s=rates.tolist(), period_s=0.1, anchor="planned"),
                pushes=[PushConfig(direction="frontal", peak_N=10.0, start_s=0.2, rise_s=0.2, hold_s=0.4, fall_s=0.2)])
            validate(scenario, source=scenario.name)
            (diagram, handles), build = _median_build(lambda: build_diagram(scenario, source=scenario.name))
            run = run_built(scenario, diagram, handles)
            timing = _timed_runs(lambda: make_simulator(scenario, diagram, handles), scenario.duration_s, reps)
            summary = run.summary()
            rows.append({"n": n, "start_sigma_min": sigma, "q0_rad": q0.tolist(),
                         "kernel_update_us": cost["kernel_update"]["median_us"], "build_s": build["build_s_median"],
                         **timing, "anchors": summary["kernel"]["anchors"], "final_status": summary["kernel"]["status"],
                         "max_measured_orientation_error_rad": summary["measured"]["orientation_error_rad"]["max"],
                         "saturated": summary["torque_Nm"]["saturated"]})
            log(f"  n = {n}: σ_min(q0) {sigma:.3f}, kernel update {rows[-1]['kernel_update_us']:.1f} µs, "
                f"1 s scenario {timing['wall_s_median']:.3f} s")
    ns = [r["n"] for r in rows]
    fits = {"kernel_update_us": _power_fit(ns, [r["kernel_update_us"] for r in rows]),
            "wall_s": _power_fit(ns, [r["wall_s_min"] for r in rows])}  # fastest run: least disturbed
    for fit in fits.values():
        fit["at_most_quadratic"] = bool(fit["exponent"] <= 2.0)
    return {"scenario": "procedural serial arm, 1 s, last n-6 joints independent at 0.1 rad/s, re-anchored "
                        "every 0.1 s (planned), frontal 10 N push 0.2-1.0 s, default servo/sensor/integrator",
            "rows": rows, "fits": fits}


# --------------------------------------------------------------------------------------------
# 6: accuracy beside speed
# --------------------------------------------------------------------------------------------
INTEGRATORS = {
    "default (scenario)": None,
    "explicit_euler, fixed 1 ms": SimulatorConfig(integration_scheme="explicit_euler", max_step_size=0.001,
                                                  use_error_control=False),
    "runge_kutta3, fixed 1 ms": SimulatorConfig(integration_scheme="runge_kutta3", max_step_size=0.001,
                                                use_error_control=False),
}


def run_with_integrator(scenario, config):
    s = copy.deepcopy(scenario)
    if config is not None:
        s.simulator = config
    diagram, handles = build_diagram(s, source=s.name)
    return run_built(s, diagram, handles)


def deviations(run, reference) -> dict:
    """Max differences of one run from the reference run, over the common log samples."""
    assert np.array_equal(run.t_s, reference.t_s)
    return {
        "max_abs_dq_rad": float(np.abs(run.q_rad - reference.q_rad).max()),
        "max_abs_d_orientation_error_rad": float(np.abs(run.orientation_error_rad["measured"]
                                                        - reference.orientation_error_rad["measured"]).max()),
        "max_abs_d_position_m": float(np.abs(run.tool_position_m["measured"]
                                             - reference.tool_position_m["measured"]).max()),
        "max_abs_d_sensor_torque_Nm": float(np.abs(run.wrench_sensor[:, :3] - reference.wrench_sensor[:, :3]).max()),
        "max_abs_d_sensor_force_N": float(np.abs(run.wrench_sensor[:, 3:] - reference.wrench_sensor[:, 3:]).max()),
    }


def bench_accuracy(log) -> dict:
    scenario = load_scenario(paper.scenario_path("paper_frontal_push"))
    reference = run_with_integrator(scenario, REFERENCE_INTEGRATOR)
    rows = [{"integrator": "runge_kutta5, accuracy 1e-10, max step 1 ms (reference)",
             "wall_s": reference.stats["simulation_wall_time_s"], "steps": reference.stats["steps"],
             "derivative_evaluations": reference.stats["derivative_evaluations"]}]
    for label, config in INTEGRATORS.items():
        run = run_with_integrator(scenario, config)
        text = _integrator_text(scenario.simulator if config is None else config)
        rows.append({"integrator": f"{text}" + (" (ours, default)" if config is None else ""),
                     "wall_s": run.stats["simulation_wall_time_s"], "steps": run.stats["steps"],
                     "derivative_evaluations": run.stats["derivative_evaluations"], **deviations(run, reference)})
        log(f"  {rows[-1]['integrator']}: max |Δq| {rows[-1]['max_abs_dq_rad']:.2e} rad, {rows[-1]['wall_s']:.3f} s")
    return {"scenario": "paper_frontal_push", "duration_s": scenario.duration_s,
            "compared_at": f"every log sample ({scenario.log_period_s:g} s)", "rows": rows}


# --------------------------------------------------------------------------------------------
# The report
# --------------------------------------------------------------------------------------------
def _git_commit():
    try:
        out = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True)
        dirty = subprocess.run(["git", "status", "--porcelain", "kernel_drake"], cwd=ROOT, capture_output=True,
                               text=True).stdout.strip()
        return out.stdout.strip() + (" (kernel_drake/ modified)" if dirty else "")
    except OSError:
        return None


def markdown(result: dict) -> str:
    meta = result["meta"]
    lines = [f"# Benchmark ({'quick' if meta['quick'] else 'full'} run)", "",
             f"{meta['date']}, Drake {meta['drake']}, Python {meta['python']}, {meta['cpus']} CPU(s), "
             f"commit {meta['commit']}, load average {meta['load_average_at_start'][0]:.2f} at the start and "
             f"{meta['load_average_at_end'][0]:.2f} at the end (1 min; above ~0.1 something else shared the CPUs). Wall times: median of {meta['timed_runs']} timed run(s) after one warm-up"
             + (" (--quick: fewer than the full run's 5)" if meta["quick"] else "") + f"; total {meta['wall_s']:.0f} s.",
             "", "## 1–2. Paper scenarios: ours against an all-C++ reference diagram", "",
             "Reference: the same plant, PidController (kp = Ī·ω², kd = Ī·2ζω) + InverseDynamics "
             "(kGravityCompensation) through an Adder, ZeroOrderHold at the servo period, TrajectorySource of our "
             "logged x_desired, same integrator and start. **The push in the reference comes from our Python "
             "`PushSource`** (no C++ system makes a time-varying ExternallyAppliedSpatialForce); the “ref, no push” "
             "column is pure C++. The reference has no eq. (7) corrections, no force sensor or feedforward, no "
             "monitors and one logger (ours: "
             f"{max(r['loggers'] for r in result['paper_scenarios'])} loggers); max |Δq| says how close it tracks to ours. "
             "PidController + InverseDynamics rather than InverseDynamicsController: the latter is a computed-torque "
             "law, M(q)(q̈_d + kp·e + kd·ė) + C(q, v)v − τ_g, a full inverse dynamics per evaluation with coupled, "
             "state-dependent gains; ours (eq. 8) is a diagonal, constant-Ī PD plus gravity, which is exactly "
             "PidController(Ī·ω², 0, Ī·2ζω) + gravity compensation.", "",
             "Times: median (fastest) of the timed runs; ratios: of the medians (of the fastest runs).", "",
             "The third reference adds what only our diagram computes and no Python is needed for: a C++ "
             "ZeroOrderHold of the plant's reaction forces at the sensor period (“ref + sensor physics”), i.e. the "
             "forward and inverse dynamics pass per sample that a physics-based force sensor needs. It separates the "
             "cost of the sensor's physics from the cost of doing the rest in Python. The fourth puts our Python "
             "ForceSensorModel itself into the reference (“ref + our sensor”, its reading feeding nothing): the least "
             "that any diagram keeping our sensor can cost, whatever the servo, source and monitors are made of.", "",
             "| scenario | build (ms) | ours (s) | RTF | steps / deriv. evals | ref, PushSource (s) | ref, no push (s) "
             "| ref + sensor physics (s) | ref + our sensor (s) | ref steps / evals | ours / ref (push) "
             "| ours / ref (no push) | ours / ref + sensor physics | ref + our sensor / ref (push) "
             "| max \\|q_ours − q_ref\\| (rad) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in result["paper_scenarios"]:
        o, rp, rn, rs = r["ours"], r["reference_push"], r["reference_no_push"], r["reference_sensor"]
        ry = r["reference_python_sensor"]
        t = lambda x: f"{x['wall_s_median']:.3f} ({x['wall_s_min']:.3f})"  # noqa: E731
        push_col = t(rp) if r["pushes"] else f"{t(rp)}, no push in scenario"
        lines.append(f"| {r['scenario']} | {r['build']['build_s_median'] * 1e3:.1f} | {t(o)} | "
                     f"{o['real_time_factor']:.1f} | {o['steps']} / {o['derivative_evaluations']} | {push_col} | "
                     f"{t(rn)} | {t(rs)} | {t(ry)} | {rp['steps']} / {rp['derivative_evaluations']} | "
                     f"{r['ours_over_reference_push']:.1f}× ({r['ours_over_reference_push_min']:.1f}×) | "
                     f"{r['ours_over_reference_no_push']:.1f}× ({r['ours_over_reference_no_push_min']:.1f}×) | "
                     f"{r['ours_over_reference_sensor']:.1f}× ({r['ours_over_reference_sensor_min']:.1f}×) | "
                     f"{r['python_sensor_over_reference_push']:.1f}× | "
                     f"{rp['max_abs_q_minus_ours_rad']:.1e} |")
    lines += ["", f"Integrator (all): {result['paper_scenarios'][0]['integrator']}; reference build "
              f"{result['paper_scenarios'][0]['reference_push']['build_s_median'] * 1e3:.1f} ms.", "",
              "### Python calls per simulated second (cProfile ncalls of the methods Drake calls, untimed run)", "",
              "| scenario | kernel_source | servo | force_sensor | pushes | monitor.measured | monitor.theoretical "
              "| all Python calls / s | reference: PushSource |", "|---|---|---|---|---|---|---|---|---|"]
    for r in result["paper_scenarios"]:
        pc = r["python_calls"]
        systems, inst = pc["systems"], pc["per_instance_calls_per_sim_s"]
        cell = lambda s: f"{systems[s]['calls_per_sim_s']:.0f}" if s in systems else "0"  # noqa: E731
        ref_calls = r["reference_push"].get("python_calls_per_sim_s", {}).get("pushes", 0.0)
        lines.append(f"| {r['scenario']} | {cell('kernel_source')} | {cell('servo')} | {cell('force_sensor')} | "
                     f"{cell('pushes')} | {inst.get('monitor.measured', 0):.0f} | {inst.get('monitor.theoretical', 0):.0f} | "
                     f"{pc['all_python_calls_per_sim_s']:.0f} | {ref_calls:.0f} |")
    frontal = next(r for r in result["paper_scenarios"] if r["scenario"] == "paper_frontal_push")
    lines += ["", "Per method (paper_frontal_push, calls per simulated second):", ""]
    for system, block in frontal["python_calls"]["systems"].items():
        methods = ", ".join(f"`{m}` {c:.0f}" for m, c in block["methods_per_sim_s"].items())
        lines.append(f"* {system}: {methods}")
    lines += ["", "Hottest of our functions by own time under cProfile (paper_frontal_push, profiled run):", "",
              "| function | ncalls | tottime (s) | cumtime (s) |", "|---|---|---|---|"]
    for h in frontal["python_calls"]["hot_functions"][:8]:
        lines.append(f"| `{h['function']}` | {h['ncalls']} | {h['tottime_s']:.3f} | {h['cumtime_s']:.3f} |")
    for r in result["paper_scenarios"]:
        w = r.get("where_time_goes")
        if not w:
            continue
        lines += ["", f"Where the wall time goes ({w['scenario']}, one run of {w['wall_s']:.3f} s with a timer around "
                  "every entry point Drake calls; exclusive times, C++ work an entry point triggers included in it; "
                  "see `entry_point_wall_times`):", "",
                  "| entry point | calls / sim s | µs per call | s per run | share of the run |", "|---|---|---|---|---|"]
        for e in w["rows"]:
            lines.append(f"| `{e['entry_point']}` | {e['calls_per_sim_s']:.0f} | {e['us_per_call']:.1f} | "
                         f"{e['s_per_run']:.3f} | {100 * e['fraction_of_wall']:.0f} % |")
        lines.append(f"| rest: Drake's C++ (plant, integrator, events, loggers) | | | {w['rest_s']:.3f} | "
                     f"{100 * w['rest_s'] / w['wall_s']:.0f} % |")

    k = result["kernel_update"]
    lines += ["", "## 3. One kernel update from Python (paper arm, random configurations)", "",
              f"{k['configurations']} configurations uniform in 90 % of the joint ranges; one call each.", "",
              "| what | median (µs) | p25–p75 (µs) |", "|---|---|---|"]
    for key, label in (("kernel_update", "kernel update as the source does it: `KernelSolver(7, [6])(jacobian(arm, q))`"),
                       ("checked_kernel_update", "checked one-shot call: `kernel_direction_from_jacobian(jacobian(arm, q), [6])`"),
                       ("jacobian", "`jacobian(arm, q)` alone"),
                       ("solve_given_jacobian", "`kernel_direction_from_jacobian(J, [6])` alone"),
                       ("source_direction", "`KernelTrajectorySource._direction` (one re-anchoring: + SVD σ_min, checks)"),
                       ("sensibility_svd_eigen", "`sensibility(arm, q)` (SVD + eigen, contrast)")):
        if key not in k:
            continue
        c = k[key]
        lines.append(f"| {label} | {c['median_us']:.1f} | {c['p25_us']:.1f}–{c['p75_us']:.1f} |")

    rp = result["reproduce_paper"]
    lines += ["", "## 4. `python scripts/reproduce_paper.py --out <tmp>` end to end", "",
              f"{rp['wall_s']:.1f} s (exit {rp['returncode']}); the script itself reports "
              + (f"{rp['script_reported_s']:.1f} s, so interpreter start-up and imports take "
                 f"{rp['startup_and_imports_s']:.1f} s." if rp["script_reported_s"] is not None else "nothing.")]

    sc = result["scaling"]["reanchoring"]
    lines += ["", "## 5. Scaling", "", "### With the re-anchoring rate (paper_frontal_push, 3 s)", "",
              "Wall: median (fastest) of the timed runs; the fits use the fastest.", "",
              "| anchor | period (s) | re-anchoring events | anchors | final status | wall (s) | steps | extra steps |",
              "|---|---|---|---|---|---|---|---|"]
    for r in sc["rows"]:
        lines.append(f"| {r['anchor']} | {r['period_s']:g} | {r['reanchoring_events']} | {r['anchors']} | "
                     f"{r['final_status']} | {r['wall_s_median']:.3f} ({r['wall_s_min']:.3f}) | {r['steps']} | "
                     f"{r['extra_steps']} |")
    lines += ["", "Extra steps: beyond duration / servo period. They are zero-length steps (~1e-18 s) between a "
              "re-anchoring event and a servo/sensor sample that should coincide but whose times k·period and "
              "m·servo_period differ in the last bits (all events have offset 0); each costs derivative evaluations.",
              ""]
    for anchor, fit in sc["fits"].items():
        lines.append(f"* {anchor}: wall = {fit['intercept']:.3f} s + {fit['us_per_reanchoring']:.1f} µs × events, "
                     f"R² = {fit['r2']:.4f}, max relative residual {fit['max_relative_residual'] * 100:.1f} % → "
                     + ("linear in the number of re-anchorings." if fit["linear"] else "NOT linear (R² < 0.99)."))
    sj = result["scaling"]["joints"]
    lines += ["", f"### With the number of joints n ({sj['scenario']})", "",
              "1 s scenario: median (fastest) wall time; the fit of the wall time uses the fastest.", "",
              "| n | σ_min at start | kernel update (µs) | build (ms) | 1 s scenario (s) | RTF | steps | anchors | status |",
              "|---|---|---|---|---|---|---|---|---|"]
    for r in sj["rows"]:
        lines.append(f"| {r['n']} | {r['start_sigma_min']:.3f} | {r['kernel_update_us']:.1f} | {r['build_s'] * 1e3:.1f} | "
                     f"{r['wall_s_median']:.3f} ({r['wall_s_min']:.3f}) | {r['real_time_factor']:.1f} | {r['steps']} | {r['anchors']} | "
                     f"{r['final_status']} |")
    lines.append("")
    for what, fit in sj["fits"].items():
        lines.append(f"* {what} ∝ n^{fit['exponent']:.2f} (log-log fit over n = 7…12) → "
                     + ("at most quadratic in n." if fit["at_most_quadratic"] else "MORE than quadratic in n.")
                     + " (Over a range this narrow the fixed per-call cost dominates; the exponent is an upper bound "
                       "of what n adds, not an asymptote.)")

    acc = result["accuracy"]
    lines += ["", f"## 6. Accuracy beside speed ({acc['scenario']}, {acc['duration_s']:g} s, compared {acc['compared_at']})",
              "", "| integrator | wall (s) | steps / evals | max \\|Δq\\| (rad) | max \\|Δ orientation error\\| (rad) "
              "| max \\|Δ position\\| (m) | max \\|Δ sensor torque\\| (N·m) | max \\|Δ sensor force\\| (N) |",
              "|---|---|---|---|---|---|---|---|"]
    for r in acc["rows"]:
        if "max_abs_dq_rad" in r:
            cells = " | ".join(f"{r[k]:.1e}" for k in ("max_abs_dq_rad", "max_abs_d_orientation_error_rad",
                                                        "max_abs_d_position_m", "max_abs_d_sensor_torque_Nm",
                                                        "max_abs_d_sensor_force_N"))
        else:
            cells = " | ".join(["—"] * 5)
        lines.append(f"| {r['integrator']} | {r['wall_s']:.3f} | {r['steps']} / {r['derivative_evaluations']} | {cells} |")
    return "\n".join(lines) + "\n"


def run(*, out_dir="out/benchmark", quick: bool = False, reproduce: bool = True, log=print) -> dict:
    """Run every measurement and write benchmark.json and benchmark.md into `out_dir`; returns the result."""
    start = time.perf_counter()
    out = Path(out_dir)
    reps = 2 if quick else 5
    result = {"meta": {"quick": quick, "timed_runs": reps, "date": time.strftime("%Y-%m-%d %H:%M:%S"),
                       "drake": importlib.metadata.version("drake"), "python": platform.python_version(),
                       "numpy": np.__version__, "platform": platform.platform(), "cpus": os.cpu_count(),
                       "commit": _git_commit(), "load_average_at_start": os.getloadavg()}}
    log("1-2. paper scenarios, ours and the all-C++ reference")
    result["paper_scenarios"] = bench_paper_scenarios(reps=reps, log=log)
    log("3. one kernel update")
    result["kernel_update"] = kernel_update_costs(load_arm(), [6], count=500 if quick else 5000)
    k = result["kernel_update"]
    log(f"  kernel update {k['kernel_update']['median_us']:.1f} µs, Jacobian {k['jacobian']['median_us']:.1f} µs, "
        f"sensibility {k['sensibility_svd_eigen']['median_us']:.1f} µs")
    if reproduce:
        log("4. reproduce_paper.py end to end")
        result["reproduce_paper"] = bench_reproduce_paper(log)
        log(f"  {result['reproduce_paper']['wall_s']:.1f} s")
    else:
        result["reproduce_paper"] = {"command": "skipped", "returncode": None, "wall_s": float("nan"),
                                     "script_reported_s": None, "startup_and_imports_s": None}
    log("5. scaling")
    result["scaling"] = {"reanchoring": bench_reanchoring(reps=1 if quick else 3, log=log),
                         "joints": bench_joint_counts(reps=1 if quick else 3, configurations=300 if quick else 2000,
                                                      start_samples=150 if quick else 600, log=log)}
    log("6. accuracy")
    result["accuracy"] = bench_accuracy(log)
    result["meta"]["wall_s"] = time.perf_counter() - start
    result["meta"]["load_average_at_end"] = os.getloadavg()
    text = markdown(result)
    write_json(out / "benchmark.json", result)
    write_atomically(out / "benchmark.md", lambda p: p.write_text(text))
    log("")
    log(text)
    log(f"wrote {out / 'benchmark.json'} and {out / 'benchmark.md'} in {result['meta']['wall_s']:.0f} s")
    return result


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="fewer timed runs and samples: about a minute")
    parser.add_argument("--out", default="out/benchmark", help="output directory (default: out/benchmark)")
    parser.add_argument("--no-reproduce", action="store_true", help="skip timing scripts/reproduce_paper.py")
    args = parser.parse_args(argv)
    return run_guarded("benchmark", lambda: run(out_dir=args.out, quick=args.quick,
                                                reproduce=not args.no_reproduce) and 0)


if __name__ == "__main__":
    sys.exit(main())
