"""Compare the paper's method, our online kernel trajectories and the conventional methods in
the same diagram and servo, under no push and the paper's three pushes.

Writes compare.md and compare.json (max measured and theoretical orientation error, max
position error, peak torque and saturation, self-motion achieved, cost per control step of
the trajectory generation) and orientation_<push>.png into --out (default out/compare/).
"""

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from kernel_drake.cli import run_guarded
from kernel_drake.diagram import build_diagram, run_built
from kernel_drake.results import write_atomically, write_json
from kernel_drake.scenario import loads_scenario

PUSHES = ("none", "frontal", "below", "left")
PUSH_YAML = "pushes: [{direction: %s, peak_N: 10.0, start_s: 0.5, rise_s: 0.3, hold_s: 1.5, fall_s: 0.3}]"

# name -> (what it is, scenario YAML without the push)
METHODS = {
    "paper_planned_1s": ("the paper's method as it ran it: planned anchors every 1 s",
                         "kernel: {period_s: 1.0, anchor: planned}"),
    "paper_planned_none": ("one kernel trajectory, never re-anchored (the paper's push-from-below run)",
                           "kernel: {period_s: 0.0, anchor: planned}"),
    "online_measured_3ms": ("the paper's proposal taken literally: measured anchors every 3 servo samples",
                            "kernel: {period_s: 0.003, anchor: measured}"),
    "online_projected_3ms": ("projected anchors every 3 samples, midpoint segments",
                             "kernel: {period_s: 0.003, anchor: projected, integration: midpoint}"),
    "online_projected_3ms_manifold": ("projected anchors + manifold correction (drift-free)",
                                      "kernel: {period_s: 0.003, anchor: projected, integration: midpoint, "
                                      "manifold_iterations: 1}"),
    "online_projected_3ms_pose_feedback": ("projected anchors + measured-pose feedback 20/s (ours, best under pushes)",
                                           "kernel: {period_s: 0.003, anchor: projected, integration: midpoint, "
                                           "pose_feedback_gain_per_s: 20.0}"),
    "pseudoinverse_desired": ("(a) J⁺ task feedback (20/s) on the desired pose + null-space self-motion",
                              "kernel: {method: pseudoinverse, task_gain_per_s: 20.0, feedback: desired}"),
    "pseudoinverse_measured": ("(a) the same closed on the measured pose (closed-loop differential IK)",
                               "kernel: {method: pseudoinverse, task_gain_per_s: 20.0, feedback: measured}"),
    "hold_still": ("(b) holding the start configuration: no self-motion", "kernel: {rate_rad_per_s: [0.0]}"),
    "null_space_compliant": ("(c) projected anchors with a servo 10x softer along SF_0",
                             "kernel: {period_s: 0.003, anchor: projected, integration: midpoint}\n"
                             "servo: {null_space_stiffness_ratio: 0.1}"),
}


def scenario_for(method: str, push: str, duration_s: float):
    text = METHODS[method][1] + f"\nname: {method}.{push}\nduration_s: {duration_s}\n"
    if push != "none":
        text += PUSH_YAML % push + "\n"
    return loads_scenario(text, source=f"compare_methods:{method}")


def cost_per_control_step_us(scenario, repeats: int = 300) -> float:
    """Wall time of the method's trajectory generation per servo sample (µs): its anchor or step
    update (amortized over the samples between updates) plus one evaluation of x_desired."""
    diagram, handles = build_diagram(scenario)
    source = handles.source
    context = source.CreateDefaultContext()
    source.GetInputPort("q_measured").FixValue(context, handles.q0)
    servo_period = scenario.servo.period_s
    if scenario.kernel.method == "pseudoinverse":
        scratch = source.AllocateDiscreteVariables()
        update, update_period = (lambda: source._step(context, scratch)), servo_period
    elif scenario.kernel.period_s > 0:
        period = scenario.kernel.period_s

        def update():
            # Re-anchors in place, one period later each time: every call starts a new segment
            # from the last one, as in a run.
            context.SetTime(context.get_time() + period)
            source._reanchor(context, context.get_mutable_state())

        update_period = period
    else:
        update, update_period = None, np.inf
    port = source.GetOutputPort("x_desired")

    def timed(fn):
        fn()
        start = time.perf_counter()
        for _ in range(repeats):
            fn()
        return (time.perf_counter() - start) / repeats * 1e6

    def output():
        context.SetTime(context.get_time() + 1e-6)
        port.Eval(context)

    context.SetTime(0.5 * servo_period)
    per_update = timed(update) if update else 0.0
    return per_update * servo_period / update_period + timed(output)


def run(*, out_dir, duration_s: float = 3.0, methods=None, log=print) -> dict:
    out = Path(out_dir)
    methods = list(methods or METHODS)
    rows, runs = [], {}
    for method in methods:
        cost = cost_per_control_step_us(scenario_for(method, "none", duration_s))
        for push in PUSHES:
            scenario = scenario_for(method, push, duration_s)
            start = time.perf_counter()
            result = run_built(scenario, *build_diagram(scenario, source=f"compare_methods:{method}"))
            s = result.summary()
            runs[(method, push)] = result
            q7 = result.q_rad[:, -1]
            rows.append({
                "method": method,
                "push": push,
                "max_measured_orientation_error_rad": s["measured"]["orientation_error_rad"]["max"],
                "max_theoretical_orientation_error_rad": s["theoretical"]["orientation_error_rad"]["max"],
                "max_position_error_mm": s["measured"]["position_error_mm"]["max_norm"],
                "peak_torque_Nm": float(max(s["torque_Nm"]["peak_abs"])),
                "saturated": s["torque_Nm"]["saturated"],
                "self_motion_q7_travel_rad": float(abs(q7[-1] - q7[0])),
                "cost_per_control_step_us": cost,
                "kernel_status": s["kernel"]["status"],
                "wall_time_s": time.perf_counter() - start,
            })
            log(f"{method:36s} {push:8s} measured {rows[-1]['max_measured_orientation_error_rad']:.2e} rad, "
                f"q7 travel {rows[-1]['self_motion_q7_travel_rad']:.3f} rad, {cost:.1f} µs/step")
    figures = [str(_plot_push(out / f"orientation_{push}.png", push, runs, methods)) for push in PUSHES]
    ordering = _goals(rows)
    result = {"methods": {m: METHODS[m][0] for m in methods}, "rows": rows, "goals": ordering, "figures": figures,
              "duration_s": duration_s}
    write_json(out / "compare.json", result)
    markdown = markdown_table(rows, methods) + "\n\n" + "\n".join(
        f"* {'holds' if v['holds'] else 'FAILS'}: {k} ({v['detail']})" for k, v in ordering.items()) + "\n"
    write_atomically(out / "compare.md", lambda p: p.write_text(markdown))
    log("\n" + markdown)
    log(f"wrote {out}/compare.md, {out}/compare.json, {len(figures)} figures")
    return result


def _goals(rows) -> dict:
    by = {(r["method"], r["push"]): r for r in rows}
    goals = {}
    best = "online_projected_3ms_pose_feedback"
    if all((m, p) in by for m in (best, "paper_planned_1s") for p in PUSHES):
        ratios = {p: by[(best, p)]["max_measured_orientation_error_rad"] /
                  by[("paper_planned_1s", p)]["max_measured_orientation_error_rad"] for p in PUSHES[1:]}
        goals["our best online method keeps the measured orientation error under each push at most 1/5 of the "
              "paper's method (planned anchors every 1 s)"] = {
            "holds": all(r <= 0.2 for r in ratios.values()),
            "detail": ", ".join(f"{p}: {r:.3f}" for p, r in ratios.items())}
    if all((m, p) in by for m in (best, "pseudoinverse_measured") for p in PUSHES):
        goals["the pseudo-inverse baseline closed on the measured pose, compared on the same pushes"] = {
            "holds": True,
            "detail": ", ".join(
                f"{p}: ours {by[(best, p)]['max_measured_orientation_error_rad']:.2e} vs "
                f"baseline {by[('pseudoinverse_measured', p)]['max_measured_orientation_error_rad']:.2e} rad"
                for p in PUSHES)}
    return goals


def markdown_table(rows, methods) -> str:
    lines = ["| method | push | max measured orientation error [rad] | max theoretical [rad] | max position error "
             "[mm] | peak torque [N·m] | saturated | q7 travel [rad] | µs per control step |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['method']} | {r['push']} | {r['max_measured_orientation_error_rad']:.2e} | "
                     f"{r['max_theoretical_orientation_error_rad']:.2e} | {r['max_position_error_mm']:.3f} | "
                     f"{r['peak_torque_Nm']:.1f} | {'yes' if r['saturated'] else 'no'} | "
                     f"{r['self_motion_q7_travel_rad']:.3f} | {r['cost_per_control_step_us']:.1f} |")
    return "\n".join(lines)


def _plot_push(path, push, runs, methods):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8.5, 4.5))
    for i, method in enumerate(methods):
        r = runs[(method, push)]
        ax.semilogy(r.t_s, np.maximum(r.orientation_error_rad["measured"], 1e-7), label=method,
                    color=plt.get_cmap("tab10").colors[i % 10], ls="-" if i < 10 else "--")
    ax.set_title(f"Measured orientation error, push: {push} (same diagram and servo for every method)", fontsize=10)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("orientation error [rad] (log)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7, ncol=2, loc="lower right")
    fig.tight_layout()
    write_atomically(path, lambda p: fig.savefig(p, format="png", dpi=110))
    plt.close(fig)
    return path


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", default="out/compare", help="output directory (default: out/compare)")
    parser.add_argument("--duration", type=float, default=3.0, help="duration of every run (s)")
    parser.add_argument("--methods", nargs="+", choices=sorted(METHODS), help="a subset of the methods")
    args = parser.parse_args(argv)
    if not args.duration > 0:
        print(f"compare_methods: --duration: must be positive, got {args.duration}", file=sys.stderr)
        return 2
    return run_guarded("compare_methods", lambda: run(out_dir=args.out, duration_s=args.duration,
                                                     methods=args.methods) and 0)


if __name__ == "__main__":
    sys.exit(main())
