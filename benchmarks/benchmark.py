"""The measurements of `python -m benchmarks`, each returning plain dicts (benchmark.json).

1–2. `bench_paper_scenarios`: every paper scenario, ours against the all-C++ references
     (`benchmarks.reference`), with Python call counts and where the wall time goes
     (`benchmarks.profiling`);
3.   `benchmarks.scaling.kernel_update_costs`: one kernel update from Python and its parts, in µs;
4.   `bench_reproduce_paper`: `python -m kernel_drake reproduce` end to end (a subprocess);
5.   `benchmarks.scaling`: the cost against the re-anchoring rate and the number of joints n;
6.   `benchmarks.accuracy.bench_accuracy`: the default integrator and two others against RK5 at accuracy 1e-10;
7.   `bench_study`: a 40-point study serially and on a 2-worker LocalCluster, and the per-point overhead;
8.   `benchmarks.goals`: a study point against a bare simulate(), and the goals;
9.   `benchmarks.levers`: a push held per sample, a discrete plant and eq. (7) solved exactly per
     sample, measured and not kept;
10.  `benchmarks.hardware`: an ideal and a realistic-hardware run side by side.

`run(quick=..., reproduce=..., log=...)` does them all; `benchmarks.report` writes them.
"""

from __future__ import annotations

import importlib.metadata
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from benchmarks import goals as benchmark_goals
from benchmarks import levers, scaling
from benchmarks.accuracy import bench_accuracy, integrator_text
from benchmarks.contact import bench_contact
from benchmarks.hardware import bench_hardware
from benchmarks.profiling import (
    advance,
    after_run,
    count_per_instance,
    entry_point_wall_times,
    median_build,
    profile_calls,
    timed_side_by_side,
)
from benchmarks.reference import build_reference, desired_trajectory, make_reference_simulator
from benchmarks.study import bench_study
from benchmarks.system_profile import system_profile
from kernel_drake.experiments import paper
from kernel_drake.robot.arm import load_arm
from kernel_drake.sim.builder import build_diagram, make_simulator, run_built
from kernel_drake.sim.scenario import load_scenario

ROOT = Path(__file__).resolve().parent.parent
PROFILED = ("paper_three_kernels", "paper_frontal_push")  # scenarios with a per-system profile
WHERE_TIME_GOES = ("paper_single_kernel", "paper_frontal_push")  # scenarios with an entry-point breakdown
# (label, with the push, sensor) of each reference diagram timed beside ours.
REFERENCES = (
    ("reference_push", True, None),
    ("reference_no_push", False, None),
    ("reference_sensor", True, "cpp"),
    ("reference_python_sensor", True, "python"),
    ("floor", True, "minimal"),  # the reference + the minimal Python sensor (and the push where ours has one)
)


# --------------------------------------------------------------------------------------------
# 1 + 2: the paper scenarios, ours and the references
# --------------------------------------------------------------------------------------------
def _reference(scenario, run, *, push, sensor, profile: bool) -> tuple:
    """Build (median of 3) one reference tracking `run`'s x_desired: (its simulator maker, what
    it is: build times, how close it tracks, its Python calls)."""
    trajectory = desired_trajectory(run)
    reference, build = median_build(lambda: build_reference(scenario, trajectory, push=push, sensor=sensor))
    make = lambda: make_reference_simulator(scenario, reference)  # noqa: E731
    simulator = make()
    advance(simulator, scenario.duration_s)
    facts = {**build, "max_abs_q_minus_ours_rad": float(np.abs(reference.q_rad(simulator) - run.q_rad).max())}
    if profile:
        calls, _ = profile_calls(make, scenario.duration_s)
        facts["python_calls_per_sim_s"] = {s: b["calls_per_sim_s"] for s, b in calls["systems"].items()}
    return make, facts


def _ratios(ours: dict, references: dict) -> dict:
    """Ours over each reference and the floor (medians; `_min`: fastest runs; `_cpu`: CPU times),
    and the floor's and our sensor's own cost over the reference with the push."""
    out = {}
    for name in ("reference_push", "reference_no_push", "reference_sensor", "floor"):
        reference = references[name]
        out[f"ours_over_{name}"] = ours["wall_s_median"] / reference["wall_s_median"]
        out[f"ours_over_{name}_min"] = ours["wall_s_min"] / reference["wall_s_min"]
        out[f"ours_over_{name}_cpu"] = ours["cpu_s_median"] / reference["cpu_s_median"]
    push_s = references["reference_push"]["wall_s_median"]
    out["floor_over_reference_push"] = references["floor"]["wall_s_median"] / push_s
    out["python_sensor_over_reference_push"] = references["reference_python_sensor"]["wall_s_median"] / push_s
    return out


def bench_paper_scenario(name: str, *, reps: int) -> dict:
    """One paper scenario: our build and timed runs, Python calls, and the four references."""
    scenario = load_scenario(paper.scenario_path(name))
    T = scenario.duration_s
    (diagram, handles), build = median_build(lambda: build_diagram(scenario))
    make = lambda: make_simulator(scenario, diagram, handles)  # noqa: E731
    run = run_built(scenario, diagram, handles)  # untimed: gives x_desired for the references
    after = after_run(handles)  # ours: the simulation and what is computed from its logs after it
    calls, entry_keys = profile_calls(make, T, after)
    calls["per_instance_calls_per_sim_s"] = count_per_instance(make, T, handles, entry_keys)
    built = {
        label: _reference(scenario, run, push=push, sensor=sensor, profile=label == "reference_push")
        for label, push, sensor in REFERENCES
    }
    # Ours and the references timed side by side: their runs interleaved.
    timings = timed_side_by_side({"ours": make} | {k: m for k, (m, _) in built.items()}, T, reps, {"ours": after})
    ours = timings["ours"]
    references = {label: {**timings[label], **facts} for label, (_, facts) in built.items()}
    return {
        "scenario": name,
        "duration_s": T,
        "pushes": len(scenario.pushes),
        "loggers": len(handles.loggers),
        "kernel_period_s": scenario.kernel.period_s,
        "anchor": scenario.kernel.anchor,
        "integrator": integrator_text(scenario.simulator),
        "build": build,
        "ours": ours,
        "where_time_goes": entry_point_wall_times(scenario) if name in WHERE_TIME_GOES else None,
        "python_calls": calls,
        **references,
        **_ratios(ours, references),
    }


def bench_system_profiles(*, reps: int, log) -> list:
    """The per-system profile (`benchmarks.system_profile`) of each of PROFILED."""
    profiles = []
    for name in PROFILED:
        profile = system_profile(load_scenario(paper.scenario_path(name)), reps=reps)
        log(f"  {name}: whole {profile['whole_s']:.3f} s, rows sum to {100 * profile['sum_over_whole']:.0f} %")
        profiles.append(profile)
    return profiles


def bench_paper_scenarios(*, reps, log) -> list:
    rows = []
    for name in paper.EXPERIMENTS:
        row = bench_paper_scenario(name, reps=reps)
        rows.append(row)
        ours, (rp, rn, rs, ry, rf) = row["ours"], (row[label] for label, _, _ in REFERENCES)
        log(
            f"  {name}: ours {ours['wall_s_median']:.3f} s (RTF {ours['real_time_factor']:.1f}), "
            f"reference {rp['wall_s_median']:.3f} s with the push, {rn['wall_s_median']:.3f} s without, "
            f"{rs['wall_s_median']:.3f} s with the push and sampled reaction forces, "
            f"{ry['wall_s_median']:.3f} s with the push and our Python sensor, floor {rf['wall_s_median']:.3f} s; "
            f"ours/ref {row['ours_over_reference_push']:.1f}× / {row['ours_over_reference_no_push']:.1f}× / "
            f"{row['ours_over_reference_sensor']:.1f}×, ours/floor {row['ours_over_floor']:.2f}×"
        )
    return rows


# --------------------------------------------------------------------------------------------
# 4: the paper's reproduction end to end
# --------------------------------------------------------------------------------------------
def bench_reproduce_paper(log) -> dict:
    with tempfile.TemporaryDirectory(prefix="bench_reproduce_") as tmp:
        command = [sys.executable, "-m", "kernel_drake", "reproduce", "--out", tmp]
        start = time.perf_counter()
        result = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=1800)
        wall = time.perf_counter() - start
        summary = Path(tmp) / "summary.json"
        inner = json.loads(summary.read_text()).get("wall_time_s") if summary.is_file() else None
    if result.returncode != 0:
        log(result.stderr[-2000:])
    return {
        "command": "python -m kernel_drake reproduce --out <tmp>",
        "returncode": result.returncode,
        "wall_s": wall,
        "script_reported_s": inner,
        "startup_and_imports_s": None if inner is None else wall - inner,
    }


SKIPPED_REPRODUCE = {
    "command": "skipped",
    "returncode": None,
    "wall_s": float("nan"),
    "script_reported_s": None,
    "startup_and_imports_s": None,
}


def bench_realistic_hardware(log) -> dict:
    """10: an ideal and a realistic-hardware run side by side (`benchmarks.hardware`)."""
    log("10. realistic hardware against ideal")
    return bench_hardware(log=log)


# --------------------------------------------------------------------------------------------
# All of it
# --------------------------------------------------------------------------------------------
def _git_commit() -> str | None:
    """The checkout's short commit (and whether kernel_drake/ differs from it); None outside a git
    checkout or without git."""
    try:
        out = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True)
        if out.returncode != 0 or not out.stdout.strip():
            return None
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "kernel_drake"], cwd=ROOT, capture_output=True, text=True
        ).stdout.strip()
        return out.stdout.strip() + (" (kernel_drake/ modified)" if dirty else "")
    except OSError:
        return None


def _meta(quick: bool, reps: int) -> dict:
    return {
        "quick": quick,
        "timed_runs": reps,
        "date": time.strftime("%Y-%m-%d %H:%M:%S"),
        "drake": importlib.metadata.version("drake"),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "platform": platform.platform(),
        "cpus": os.cpu_count(),
        "commit": _git_commit(),
        "load_average_at_start": os.getloadavg(),
    }


def run(*, quick: bool = False, reproduce: bool = True, log=print) -> dict:
    """Every measurement (--quick: 2 timed runs instead of 5, 1 instead of 3 in the scaling runs,
    fewer random configurations); the result that benchmark.json holds."""
    start = time.perf_counter()
    reps = 2 if quick else 5
    result = {"meta": _meta(quick, reps)}
    log("1-2. paper scenarios, ours and the all-C++ reference")
    result["paper_scenarios"] = bench_paper_scenarios(reps=reps, log=log)
    log("   the per-system profile")
    result["system_profile"] = bench_system_profiles(reps=2 if quick else 3, log=log)
    log("3. one kernel update")
    k = result["kernel_update"] = scaling.kernel_update_costs(load_arm(), [6], count=500 if quick else 5000)
    log(
        f"  kernel update {k['kernel_update']['median_us']:.1f} µs, Jacobian {k['jacobian']['median_us']:.1f} µs, "
        f"sensibility {k['sensibility_svd_eigen']['median_us']:.1f} µs"
    )
    if reproduce:
        log("4. python -m kernel_drake reproduce end to end")
        result["reproduce_paper"] = bench_reproduce_paper(log)
        log(f"  {result['reproduce_paper']['wall_s']:.1f} s")
    else:
        result["reproduce_paper"] = dict(SKIPPED_REPRODUCE)
    log("5. scaling")
    result["scaling"] = {
        "reanchoring": scaling.bench_reanchoring(reps=1 if quick else 3, log=log),
        "joints": scaling.bench_joint_counts(
            reps=1 if quick else 3, configurations=300 if quick else 2000, start_samples=150 if quick else 600, log=log
        ),
    }
    log("6. accuracy")
    result["accuracy"] = bench_accuracy(log)
    log("7. studies on Dask")
    result["study"] = bench_study(log=log)
    log("8. a study point against a bare simulate()")
    result["study_point"] = benchmark_goals.bench_study_point(reps=3 if quick else 5, log=log)
    log("9. arrangements measured and not kept")
    result["levers"] = {
        "held_pushes": levers.bench_held_pushes(reps=1 if quick else 3, log=log),
        "discrete_plant": levers.bench_discrete_plant(reps=1 if quick else 3, log=log),
        "exact_corrections": levers.bench_exact_corrections(reps=2 if quick else 5, log=log),
    }
    result["hardware"] = bench_realistic_hardware(log)
    result["contact"] = bench_contact(reps=1 if quick else 3, log=log)
    result["meta"]["wall_s"] = time.perf_counter() - start
    result["meta"]["load_average_at_end"] = os.getloadavg()
    return result
