"""The paper's method, our online kernel trajectories and the conventional methods, compared in
the same diagram and servo under no push and the paper's three pushes (`kernel-drake compare`).

Per method and push: the max measured and theoretical orientation error, the max position error,
the peak torque and saturation, the self-motion achieved (q7 travel) and the cost per control
step of the trajectory generation. Then

* the **goals**, which can fail: our best online method keeps the measured orientation error
  under each push at most `MAX_ERROR_RATIO_TO_PAPER` of the paper's method's;
* the **comparisons**, numbers side by side with no verdict: our best method against the
  pseudo-inverse baseline closed on the measured pose.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from kernel_drake.experiments.method_table import METHODS, PUSH_YAML, PUSHES
from kernel_drake.outputs import OutputDirectory, markdown_table, write_file, write_json, wrote_line
from kernel_drake.sim.builder import build_diagram, run_built
from kernel_drake.sim.scenario import loads_scenario
from kernel_drake.studies.evaluations import Evaluation
from kernel_drake.studies.scenario_set import run_scenarios
from kernel_drake.viz import method_plots

PAPER_METHOD = "paper_planned_1s"
BEST_METHOD = "online_projected_3ms_pose_feedback"
BASELINE_METHOD = "pseudoinverse_measured"
MAX_ERROR_RATIO_TO_PAPER = 1 / 5  # the goal: our best method's error under a push / the paper method's
ERROR = "max_measured_orientation_error_rad"


def scenario_text(method: str, push: str, duration_s: float) -> str:
    """The scenario text of `method` under `push` (one of PUSHES) for `duration_s` seconds."""
    text = METHODS[method].yaml + f"\nname: {method}.{push}\nduration_s: {duration_s}\n"
    return text + (PUSH_YAML % push + "\n" if push != "none" else "")


def scenario_for(method: str, push: str, duration_s: float, overrides=()):
    """The scenario of `method` under `push` (one of PUSHES) for `duration_s` seconds, with
    `overrides` (PATH=VALUE, the command's --set) applied."""
    return loads_scenario(scenario_text(method, push, duration_s), source=f"compare_methods:{method}",
                          overrides=overrides)  # fmt: skip


def _timed_us(fn, repeats: int) -> float:
    """Mean wall time of fn() in µs over `repeats` calls, after one warm-up call."""
    fn()
    start = time.perf_counter()
    for _ in range(repeats):
        fn()
    return (time.perf_counter() - start) / repeats * 1e6


def update_period_s(scenario) -> float:
    """How often the scenario's trajectory source updates (s): every servo sample for the
    pseudo-inverse, every kernel period for re-anchored kernel trajectories, never (inf) else."""
    if scenario.kernel.method == "pseudoinverse":
        return scenario.servo.period_s
    return scenario.kernel.period_s if scenario.kernel.period_s > 0 else np.inf


def source_context(scenario):
    """(the scenario's trajectory source, a context of it with q_measured fixed at the start)."""
    _, handles = build_diagram(scenario)
    context = handles.source.CreateDefaultContext()
    handles.source.GetInputPort("q_measured").FixValue(context, handles.q0)
    return handles.source, context


def anchor_update(source, context, period_s: float):
    """A function that advances the context by `period_s` and applies one anchor (or step) update
    there: the source's forced unrestricted update, computed into a scratch state and copied back,
    so that each call starts a new segment (or step) from the last one, as in a run."""
    scratch = context.Clone()
    scratch_state = scratch.get_mutable_state()

    def update():
        context.SetTime(context.get_time() + period_s)
        source.CalcForcedUnrestrictedUpdate(context, scratch_state)
        context.SetStateAndParametersFrom(scratch)

    return update


def cost_per_control_step_us(scenario, repeats: int = 300) -> float:
    """Wall time of the method's trajectory generation per servo sample (µs): its anchor or step
    update (`anchor_update`, amortized over the samples between updates) plus one evaluation of
    x_desired."""
    source, context = source_context(scenario)
    servo_period, period = scenario.servo.period_s, update_period_s(scenario)
    port = source.GetOutputPort("x_desired")

    def output():
        context.SetTime(context.get_time() + 1e-6)
        port.Eval(context)

    context.SetTime(0.5 * servo_period)
    per_update = _timed_us(anchor_update(source, context, period), repeats) if np.isfinite(period) else 0.0
    return per_update * servo_period / period + _timed_us(output, repeats)


def method_point(scenario, *, logs: bool = False) -> tuple[dict, dict]:
    """The "compare" evaluation (a study point: `kernel_drake.studies.scenario_set`): ({"row": the
    run's figures of the table, "stats": {"stopped_early": …}}, {"run": the Run, for the figures})."""
    start = time.perf_counter()
    result = run_built(scenario, *build_diagram(scenario))
    s = result.summary()
    q7 = result.q_rad[:, -1]
    row = {
        ERROR: s["measured"]["orientation_error_rad"]["max"],
        "max_theoretical_orientation_error_rad": s["theoretical"]["orientation_error_rad"]["max"],
        "max_position_error_mm": s["measured"]["position_error_mm"]["max_norm"],
        "peak_torque_Nm": float(max(s["torque_Nm"]["peak_abs"])),
        "saturated": s["torque_Nm"]["saturated"],
        "self_motion_q7_travel_rad": float(abs(q7[-1] - q7[0])),
        "kernel_status": s["kernel"]["status"],
        "wall_time_s": time.perf_counter() - start,
    }
    return {"row": row, "stats": {"stopped_early": result.stats.get("stopped_early")}}, {"run": result}


COMPARE = Evaluation("compare", method_point, (f"row.{ERROR}",))


def run_rows(methods, duration_s: float, log=print, *, overrides=(), workers=None, scheduler=None):
    """(rows, runs by (method, push)) of every method under every push with `overrides` (the --set),
    the runs as study points (`run_scenarios`: the study engine's progress, a LocalCluster of `workers`
    or the scheduler at `scheduler`); each method's cost per control step measured here,
    one after another."""
    cost = {method: cost_per_control_step_us(scenario_for(method, "none", duration_s, overrides)) for method in methods}
    cases = [(method, push) for method in methods for push in PUSHES]
    loaded = [(f"compare_methods:{m}", scenario_for(m, p, duration_s, overrides)) for m, p in cases]
    texts = [scenario_text(m, p, duration_s) for m, p in cases]
    points = run_scenarios(loaded, COMPARE, overrides=overrides, texts=texts, workers=workers, scheduler=scheduler,
                           label="compare", log=log)  # fmt: skip
    rows, runs = [], {}
    for (method, push), point in zip(cases, points):
        row = dict(point["record"]["summary"]["row"])
        status, wall = row.pop("kernel_status"), row.pop("wall_time_s")  # the table's order: cost first
        rows.append({"method": method, "push": push, **row, "cost_per_control_step_us": cost[method],
                     "kernel_status": status, "wall_time_s": wall})  # fmt: skip
        runs[(method, push)] = point["arrays"]["run"]
    return rows, runs


def _errors(rows, method, pushes):
    """{push: the method's max measured orientation error} if every push was run, else None."""
    by = {(r["method"], r["push"]): r[ERROR] for r in rows}
    if not all((method, p) in by for p in pushes):
        return None
    return {p: by[(method, p)] for p in pushes}


def goals(rows) -> dict:
    """The goals that can fail, each {"holds": bool, "detail": str} (those whose runs are in rows)."""
    ours, paper = _errors(rows, BEST_METHOD, PUSHES[1:]), _errors(rows, PAPER_METHOD, PUSHES[1:])
    if ours is None or paper is None:
        return {}
    ratios = {p: ours[p] / paper[p] for p in ours}
    return {
        "our best online method keeps the measured orientation error under each push at most 1/5 of the "
        "paper's method (planned anchors every 1 s)": {
            "holds": all(r <= MAX_ERROR_RATIO_TO_PAPER for r in ratios.values()),
            "ratios": ratios,
            "detail": ", ".join(f"{p}: {r:.3f}" for p, r in ratios.items()),
        }
    }


def comparisons(rows) -> dict:
    """Numbers side by side, without a verdict: our best method against the pseudo-inverse
    baseline closed on the measured pose (max measured orientation error, rad, per push)."""
    ours, baseline = _errors(rows, BEST_METHOD, PUSHES), _errors(rows, BASELINE_METHOD, PUSHES)
    if ours is None or baseline is None:
        return {}
    return {
        "the pseudo-inverse baseline closed on the measured pose, compared on the same pushes": {
            "ours_rad": ours,
            "baseline_rad": baseline,
            "detail": ", ".join(f"{p}: ours {ours[p]:.2e} vs baseline {baseline[p]:.2e} rad" for p in PUSHES),
        }
    }


HEADER = (
    "method",
    "push",
    "max measured orientation error [rad]",
    "max theoretical [rad]",
    "max position error [mm]",
    "peak torque [N·m]",
    "saturated",
    "q7 travel [rad]",
    "µs per control step",
)


def markdown(rows, goals: dict, comparisons: dict) -> str:
    """compare.md: the table, then the goals (holds/FAILS) and the comparisons."""
    table = markdown_table(
        HEADER,
        [
            (
                r["method"],
                r["push"],
                f"{r[ERROR]:.2e}",
                f"{r['max_theoretical_orientation_error_rad']:.2e}",
                f"{r['max_position_error_mm']:.3f}",
                f"{r['peak_torque_Nm']:.1f}",
                "yes" if r["saturated"] else "no",
                f"{r['self_motion_q7_travel_rad']:.3f}",
                f"{r['cost_per_control_step_us']:.1f}",
            )
            for r in rows
        ],
    )
    lines = [f"* {'holds' if v['holds'] else 'FAILS'}: {k} ({v['detail']})" for k, v in goals.items()]
    lines += [f"* compared: {k} ({v['detail']})" for k, v in comparisons.items()]
    return table + "\n\n" + "\n".join(lines) + "\n"


def compare(*, out_dir, duration_s: float = 3.0, methods=None, overrides=(), log=print, workers=None,
            scheduler=None) -> dict:  # fmt: skip
    """Run the comparison with `overrides` (the --set; on the study engine: a LocalCluster of `workers`,
    or the scheduler at `scheduler`); write compare.json, compare.md and orientation_<push>.png into out_dir."""
    out = Path(out_dir)
    methods = list(methods or METHODS)
    rows, runs = run_rows(methods, duration_s, log, overrides=overrides, workers=workers, scheduler=scheduler)
    figures = [f"orientation_{push}.png" for push in PUSHES]
    result = {
        "methods": {m: METHODS[m].description for m in methods},
        "rows": rows,
        "goals": goals(rows),
        "comparisons": comparisons(rows),
        "figures": figures,
        "duration_s": duration_s,
    }
    text = markdown(rows, result["goals"], result["comparisons"])
    with OutputDirectory(out) as staging:
        for push, figure in zip(PUSHES, figures):
            method_plots.methods_orientation(staging / figure, push, runs, methods)
        write_json(staging / "compare.json", result)
        write_file(staging / "compare.md", lambda p: p.write_text(text))
    log("\n" + text)
    log(wrote_line(out, ["compare.json", "compare.md", *figures]))
    return result
