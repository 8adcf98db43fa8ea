"""Holding still, the linear law and the force-aware law under one push (`kernel-drake force-aware`).

Each method is the same scenario (a `kernel.law: force_aware` file, `diagrams/force_aware_push*.yaml`)
with the kernel section overridden; each run is judged by the **held** criterion (`kernel_drake.systems.watchdog`): the
measured tool pose within `HELD_DEVIATION_RAD` and `HELD_DEVIATION_M` of the reference pose, no
torque saturation longer than `HELD_SATURATION_S` (contiguous log samples), no early stop. Per
run: the start posture's static limit along the push, the largest push held (the push magnitude
reached before the criterion first failed), the peak push, the max deviations, the longest
saturation, the torque margin at the end (`kernel_drake.kinematics.force_aware.torque_margin` of the measured
wrench) and the static limit of the final posture.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from kernel_drake.kinematics.capacity import static_limit_N
from kernel_drake.kinematics.force_aware import margins_along
from kernel_drake.kinematics.law_config import CALIBRATED_Q7_RATE_RAD_PER_S
from kernel_drake.outputs import markdown_table
from kernel_drake.sim.builder import build_diagram, run_built
from kernel_drake.sim.scenario import load_scenario
from kernel_drake.studies.evaluations import Evaluation
from kernel_drake.systems.pushes import push_direction_W
from kernel_drake.systems.watchdog import HELD_DEVIATION_M, HELD_DEVIATION_RAD, HELD_SATURATION_S
from kernel_drake.viz.plots import TAB10, save

METHODS = ("holding_still", "linear", "linear_reversed", "force_aware")


def _linear_rates(m: int, sense: float) -> list[float]:
    """The paper's calibrated rate on each independent joint, in the senses of the shipped files
    (diagrams/paper_*.yaml: +; diagrams/arm8_*.yaml: +, −), times `sense`."""
    return [sense * CALIBRATED_Q7_RATE_RAD_PER_S * (-1.0) ** i for i in range(m)]


def method_overrides(method: str, m: int) -> list[str]:
    """The `--set` overrides that turn a force-aware scenario into `method` (m independent joints)."""
    if method == "force_aware":
        return []
    rates = {"holding_still": [0.0] * m, "linear": _linear_rates(m, 1.0), "linear_reversed": _linear_rates(m, -1.0)}
    return ["kernel.law=linear", f"kernel.rate_rad_per_s={rates[method]}"]


def load_method(path, method: str, overrides=()):
    """The scenario at `path` (with `overrides`, PATH=VALUE) run with `method`."""
    return load_scenario(path, overrides=method_scenario_overrides(path, method, overrides))


def method_scenario_overrides(path, method: str, overrides=()) -> list[str]:
    """The overrides of the scenario at `path` that run it with `method`: `overrides`, then the method's."""
    m = len(load_scenario(path, overrides=overrides).kernel.independent_joints)
    return [*overrides, *method_overrides(method, m)]


def force_aware_point(scenario, *, logs: bool = False) -> tuple[dict, dict]:
    """The "force_aware" evaluation (a study point: `kernel_drake.studies.scenario_set`): ({"result":
    `evaluate`'s numbers, "stats": {"stopped_early": …}}, {"series": what `figure` draws of the run})."""
    diagram, handles = build_diagram(scenario)
    run = run_built(scenario, diagram, handles)
    summary = {
        "result": evaluate(scenario, run, handles.arm),
        "stats": {"stopped_early": run.stats.get("stopped_early")},
    }
    return summary, {"series": run_series(scenario, run, handles.arm)}


def _longest_true_s(flags: np.ndarray, t_s: np.ndarray) -> tuple[float, float]:
    """(longest contiguous run of True (s, samples × log period), time it first exceeded
    HELD_SATURATION_S (inf if never))."""
    period = float(t_s[1] - t_s[0]) if len(t_s) > 1 else 0.0
    longest, count, first = 0, 0, np.inf
    for i, flag in enumerate(flags):
        count = count + 1 if flag else 0
        longest = max(longest, count)
        if count * period > HELD_SATURATION_S and first == np.inf:
            first = float(t_s[i])
    return longest * period, first


def evaluate(scenario, run, arm) -> dict:
    """The numbers of the module docstring for one run of `scenario` (one push)."""
    t = run.t_s
    d = push_direction_W(scenario.pushes[0])
    push_N = np.linalg.norm(run.push_W_N, axis=1)
    o, p = run.orientation_error_rad["measured"], np.linalg.norm(run.position_error_m["measured"], axis=1)
    saturation_s, saturation_fail = _longest_true_s(run.saturated.any(axis=1), t)
    failures = [t[o > HELD_DEVIATION_RAD][:1], t[p > HELD_DEVIATION_M][:1], [saturation_fail]]
    stop = run.stats.get("stopped_early")
    if stop:
        failures.append([stop["at_s"]])
    failed_at = min((float(f[0]) for f in failures if len(f)), default=np.inf)
    held_N = float(push_N[t < failed_at].max(initial=0.0))
    margin = margins_along(arm, run.q_rad[-1:], run.wrench_sensor[-1:], scenario.kernel.force_aware.softmin_sharpness)
    return {
        "static_limit_start_N": static_limit_N(arm, run.q_rad[0], d, scenario.pushes[0].point_m),
        "peak_push_N": float(push_N.max()),
        "held": bool(failed_at == np.inf),
        "held_push_N": held_N,
        "failed_at_s": None if failed_at == np.inf else failed_at,
        "max_orientation_deviation_rad": float(o.max()),
        "max_position_deviation_m": float(p.max()),
        "longest_saturation_s": saturation_s,
        "final_margin": float(margin[0]),
        "static_limit_final_N": static_limit_N(arm, run.q_rad[-1], d, scenario.pushes[0].point_m),
        "stopped_early": stop["reason"] if stop else None,
    }


def limits_along(scenario, run, arm, every: int = 10) -> tuple[np.ndarray, np.ndarray]:
    """(t, static limit (N) of the measured posture along the push) every `every` log samples."""
    d = push_direction_W(scenario.pushes[0])
    rows = range(0, len(run.t_s), every)
    return run.t_s[::every], np.array([static_limit_N(arm, run.q_rad[i], d, scenario.pushes[0].point_m) for i in rows])


def table(results: dict) -> str:
    """A Markdown table of `results[(scenario name, method)]` (from `evaluate`)."""
    rows = [
        [name, method, f"{r['static_limit_start_N']:.1f}", f"{r['peak_push_N']:.1f}", "yes" if r["held"] else "no",
         f"{r['held_push_N']:.1f}", f"{r['max_orientation_deviation_rad'] * 1e3:.2f}",
         f"{r['max_position_deviation_m'] * 1e3:.2f}", f"{r['longest_saturation_s'] * 1e3:.0f}",
         f"{r['final_margin']:.3f}", f"{r['static_limit_final_N']:.1f}"]
        for (name, method), r in results.items()
    ]  # fmt: skip
    header = ["scenario", "method", "static limit at start [N]", "peak push [N]", "held", "held push [N]",
              "max orientation dev. [mrad]", "max position dev. [mm]", "longest saturation [ms]", "final margin",
              "static limit at end [N]"]  # fmt: skip
    return markdown_table(header, rows)


FORCE_AWARE = Evaluation("force_aware", force_aware_point, ("result.held",))


def figure(path: Path, series: dict) -> Path:
    """Per scenario (a column): |push| and the static limit of the posture (N), the measured
    orientation deviation (mrad, log), the torque margin, against time, one colour per method.
    `series[name][method]` = dict(t, push_N, t_limit, limit_N, orientation_rad, margin)."""
    names = list(series)
    fig = Figure(figsize=(5.2 * len(names) + 1.8, 8.0), layout="constrained")
    axes = fig.subplots(3, len(names), sharex="col", squeeze=False)
    for col, name in enumerate(names):
        top, mid, low = axes[:, col]
        for i, (method, s) in enumerate(series[name].items()):
            colour = TAB10[i]
            if i == 0:
                top.plot(s["t"], s["push_N"], color="k", lw=2.0, label="|push|")
            top.plot(s["t_limit"], s["limit_N"], color=colour, lw=1.3, label=f"static limit, {method}")
            mid.semilogy(s["t"], np.maximum(s["orientation_rad"] * 1e3, 1e-3), color=colour, lw=1.3, label=method)
            low.plot(s["t"], s["margin"], color=colour, lw=1.3)
        mid.axhline(
            HELD_DEVIATION_RAD * 1e3, color="0.3", ls=":", lw=1.0, label=f"held: {HELD_DEVIATION_RAD * 1e3:g} mrad"
        )
        low.axhline(0.0, color="0.3", ls=":", lw=1.0)
        top.set_title(name, fontsize=9.5, loc="left")
        top.set_ylabel("force [N]")
        mid.set_ylabel("orientation deviation [mrad] (log)")
        low.set_ylabel("torque margin m (soft-min)")
        low.set_xlabel("time [s]")
        for ax in (top, mid, low):
            ax.grid(alpha=0.3, which="both")
    for ax in axes[:2, -1]:
        ax.legend(fontsize=7.5, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0)
    fig.suptitle("A push ramped beyond the start posture's static limit:\nholding still, the linear law, "
                 "the force-aware law", fontsize=10.5, fontweight="bold")  # fmt: skip
    return save(fig, path)


def run_series(scenario, run, arm) -> dict:
    """What `figure` draws of one run."""
    t_limit, limit = limits_along(scenario, run, arm)
    sharpness = scenario.kernel.force_aware.softmin_sharpness
    return {
        "t": run.t_s,
        "push_N": np.linalg.norm(run.push_W_N, axis=1),
        "t_limit": t_limit,
        "limit_N": limit,
        "orientation_rad": run.orientation_error_rad["measured"],
        "margin": margins_along(arm, run.q_rad, run.wrench_sensor, sharpness),
    }
