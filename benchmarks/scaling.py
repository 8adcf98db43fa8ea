"""What a kernel update costs from Python, and how a simulation's cost grows with the
re-anchoring rate and with the number of joints n (sections 3 and 5 of `python -m benchmarks`).

* `kernel_update_costs`: µs per call of one kernel update (Jacobian + 6×6 solve) and its parts,
  one re-anchoring's direction (`LinearKernelLaw.direction`) and `sensibility()` for contrast,
  over random configurations;
* `bench_reanchoring`: the frontal push re-anchored every 1, 0.1, 0.01, 0.001 s (planned and
  measured anchors), with a linear fit of the wall time against the number of re-anchorings;
* `bench_joint_counts`: procedural serial arms (`kernel_drake.robot.serial_arm`) of 7, 8, 9, 12 joints,
  the kernel update and a 1 s scenario from a start `choose_start` finds, with power-law fits.
"""

from __future__ import annotations

import copy
import math
import tempfile

import numpy as np

from benchmarks.profiling import advance, integrator_stats, median_build, per_call_us, timed_runs
from kernel_drake.experiments import paper
from kernel_drake.kinematics import postures
from kernel_drake.kinematics.kernel_law import HoldReason, LinearKernelLaw
from kernel_drake.kinematics.sensibility import (
    KernelSolver,
    SingularConfigurationError,
    jacobian,
    kernel_direction_from_jacobian,
    sensibility,
)
from kernel_drake.robot.arm import load_arm
from kernel_drake.robot.serial_arm import write_serial_arm
from kernel_drake.sim.builder import build_diagram, make_simulator, run_built
from kernel_drake.sim.scenario import ArmConfig, KernelConfig, PushConfig, Scenario, load_scenario

PERIODS_S = (1.0, 0.1, 0.01, 0.001)
ANCHORS = ("planned", "measured")
JOINT_COUNTS = (7, 8, 9, 12)


# --------------------------------------------------------------------------------------------
# 3: one kernel update
# --------------------------------------------------------------------------------------------
def _kernel_update(arm, q, solve, *args):
    """One kernel update from q: the Jacobian and solve(J, *args); None at a singular configuration."""
    try:
        return solve(jacobian(arm, q), *args)
    except SingularConfigurationError:
        return None


def _solved(solve, J, *args):
    try:
        return solve(J, *args)
    except SingularConfigurationError:
        return None


def kernel_update_costs(arm, independent, *, count, seed=0, with_contrast=True) -> dict:
    """µs per call over `count` random configurations: the kernel update and its parts."""
    qs = postures.uniform(arm, count, np.random.default_rng(seed), fraction=0.9)
    solver = KernelSolver(arm.n, independent)
    out = {
        "configurations": count,
        "n": arm.n,
        # As KernelTrajectorySource does it: the Jacobian and one LU solve.
        "kernel_update": per_call_us(_kernel_update, [(arm, q, solver) for q in qs]),
        "checked_kernel_update": per_call_us(
            _kernel_update, [(arm, q, kernel_direction_from_jacobian, independent) for q in qs]
        ),
    }
    if with_contrast:
        out["jacobian"] = per_call_us(jacobian, [(arm, q) for q in qs])
        out["solve_given_jacobian"] = per_call_us(
            _solved, [(kernel_direction_from_jacobian, jacobian(arm, q), independent) for q in qs]
        )
        out["sensibility_svd_eigen"] = per_call_us(sensibility, [(arm, q) for q in qs])
        # One re-anchoring's direction: the Jacobian, its σ_min and rank, the solve, the continuity
        # and velocity-limit checks, with the scenario defaults of the hold rule.
        k = KernelConfig()
        law = LinearKernelLaw(
            arm,
            independent,
            [0.1] * len(independent),
            min_singular_value=k.min_singular_value,
            limit_margin_rad=k.limit_margin_rad,
        )
        out["law_direction"] = per_call_us(law.direction, [(q, None) for q in qs])
    return out


# --------------------------------------------------------------------------------------------
# 5: scaling with the re-anchoring rate and with n
# --------------------------------------------------------------------------------------------
def linear_fit(x, y) -> dict:
    x, y = np.asarray(x, float), np.asarray(y, float)
    slope, intercept = np.polyfit(x, y, 1)
    fitted = slope * x + intercept
    ss_res, ss_tot = float(((y - fitted) ** 2).sum()), float(((y - y.mean()) ** 2).sum())
    return {
        "slope": float(slope),
        "intercept": float(intercept),
        "r2": 1.0 - ss_res / ss_tot if ss_tot > 0 else 1.0,
        "max_relative_residual": float(np.max(np.abs(y - fitted) / y)),
    }


def power_fit(x, y) -> dict:
    exponent, log_c = np.polyfit(np.log(np.asarray(x, float)), np.log(np.asarray(y, float)), 1)
    return {"exponent": float(exponent), "coefficient": float(math.exp(log_c))}


def _reanchoring_row(base: Scenario, anchor: str, period: float, *, reps: int) -> dict:
    scenario = copy.deepcopy(base)
    scenario.kernel.period_s = period
    scenario.kernel.anchor = anchor
    scenario.validate()
    T = scenario.duration_s
    diagram, handles = build_diagram(scenario)
    run = run_built(scenario, diagram, handles)  # also the warm-up
    walls = []
    for _ in range(reps):
        simulator = make_simulator(scenario, diagram, handles)
        walls.append(advance(simulator, T))
    events = sum(1 for k in range(1, int(T / period) + 2) if k * period < T - 1e-9)
    summary = run.summary()
    steps = simulator.get_integrator().get_num_steps_taken()
    extra = steps - round(T / scenario.servo.period_s) if scenario.servo.period_s > 0 else None
    return {
        "anchor": anchor,
        "period_s": period,
        "reanchoring_events": events,
        "extra_steps": extra,
        "anchors": int(run.anchor_count[-1]),
        "final_status": summary["kernel"]["status"],
        "wall_s_median": float(np.median(walls)),
        "wall_s_min": float(min(walls)),
        "wall_s_runs": walls,
        "timed_runs": reps,
        "max_measured_orientation_error_rad": summary["measured"]["orientation_error_rad"]["max"],
        **integrator_stats(simulator),
    }


def bench_reanchoring(*, reps, log) -> dict:
    base = load_scenario(paper.scenario_path("paper_frontal_push"))
    rows = []
    for anchor in ANCHORS:
        for period in PERIODS_S:
            rows.append(_reanchoring_row(base, anchor, period, reps=reps))
            log(
                f"  re-anchoring {anchor:8s} every {period:g} s: {rows[-1]['anchors']} anchors, "
                f"{rows[-1]['wall_s_median']:.3f} s"
            )
    fits = {}
    for anchor in ANCHORS:
        sub = [r for r in rows if r["anchor"] == anchor]
        # Fitted on the fastest run of each point: the one least disturbed by other load on the machine.
        fit = linear_fit([r["reanchoring_events"] for r in sub], [r["wall_s_min"] for r in sub])
        fit["us_per_reanchoring"] = fit["slope"] * 1e6
        fit["linear"] = bool(fit["r2"] >= 0.99)
        fits[anchor] = fit
    return {"scenario": "paper_frontal_push", "rows": rows, "fits": fits}


def choose_start(arm, independent, rates, *, samples, duration_s, period_s, seed=0):
    """Random search for the start maximizing σ_min (kernel_drake.kinematics.sensibility) among the
    configurations whose planned kernel trajectory keeps moving for the whole scenario, with
    margins: σ_min ≥ 0.05, 0.1 rad inside the joint limits, every joint rate ≤ 0.3 rad/s (3× the
    independent joints' 0.1 rad/s, so the servo's start transient stays far from the torque limits)."""
    candidates = postures.uniform(arm, samples, np.random.default_rng(seed), fraction=0.7)
    sigmas = np.array([sensibility(arm, q).sigma_min for q in candidates])
    law = LinearKernelLaw(
        arm, independent, rates, min_singular_value=0.05, limit_margin_rad=0.1, v_limit_rad_per_s=np.full(arm.n, 0.3)
    )
    for i in np.argsort(-sigmas):
        if law.rollout_holds(candidates[i], duration_s=duration_s, period_s=period_s) == HoldReason.MOVING:
            return candidates[i], float(sigmas[i])
    raise RuntimeError(f"no regular start found for the {arm.n}-joint arm")


def _joint_count_row(folder, n: int, *, reps, configurations, start_samples) -> dict:
    """The procedural n-joint arm: its kernel update cost and a timed 1 s frontal-push scenario."""
    path = write_serial_arm(folder, n)
    arm = load_arm(path)
    independent, rates = list(range(6, n)), np.full(n - 6, 0.1)
    q0, sigma = choose_start(arm, independent, rates, samples=start_samples, duration_s=1.0, period_s=0.1)
    cost = kernel_update_costs(arm, independent, count=configurations, with_contrast=False)
    scenario = Scenario(
        name=f"serial_{n}dof",
        duration_s=1.0,
        arm=ArmConfig(model=str(path), q0_rad=q0.tolist()),
        kernel=KernelConfig(
            independent_joints=[arm.joint_names[j] for j in independent],
            rate_rad_per_s=rates.tolist(),
            period_s=0.1,
            anchor="planned",
        ),
        pushes=[PushConfig(direction="frontal", peak_N=10.0, start_s=0.2, rise_s=0.2, hold_s=0.4, fall_s=0.2)],
    )
    scenario.validate()
    (diagram, handles), build = median_build(lambda: build_diagram(scenario))
    summary = run_built(scenario, diagram, handles).summary()
    timing = timed_runs(lambda: make_simulator(scenario, diagram, handles), scenario.duration_s, reps)
    return {
        "n": n,
        "start_sigma_min": sigma,
        "q0_rad": q0.tolist(),
        "kernel_update_us": cost["kernel_update"]["median_us"],
        "build_s": build["build_s_median"],
        **timing,
        "anchors": summary["kernel"]["anchors"],
        "final_status": summary["kernel"]["status"],
        "max_measured_orientation_error_rad": summary["measured"]["orientation_error_rad"]["max"],
        "saturated": summary["torque_Nm"]["saturated"],
    }


def bench_joint_counts(*, reps, configurations, start_samples, log) -> dict:
    rows = []
    with tempfile.TemporaryDirectory(prefix="bench_arms_") as tmp:
        for n in JOINT_COUNTS:
            rows.append(_joint_count_row(tmp, n, reps=reps, configurations=configurations, start_samples=start_samples))
            log(
                f"  n = {n}: σ_min(q0) {rows[-1]['start_sigma_min']:.3f}, kernel update "
                f"{rows[-1]['kernel_update_us']:.1f} µs, 1 s scenario {rows[-1]['wall_s_median']:.3f} s"
            )
    ns = [r["n"] for r in rows]
    fits = {
        "kernel_update_us": power_fit(ns, [r["kernel_update_us"] for r in rows]),
        "wall_s": power_fit(ns, [r["wall_s_min"] for r in rows]),
    }  # fastest run: least disturbed
    for fit in fits.values():
        fit["at_most_quadratic"] = bool(fit["exponent"] <= 2.0)
    return {
        "scenario": "procedural serial arm, 1 s, last n-6 joints independent at 0.1 rad/s, re-anchored "
        "every 0.1 s (planned), frontal 10 N push 0.2-1.0 s, default servo/sensor/integrator",
        "rows": rows,
        "fits": fits,
    }
