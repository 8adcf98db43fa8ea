"""benchmark.md from the result of `benchmarks.benchmark.run` (one function per section), and
writing benchmark.json and benchmark.md."""

from __future__ import annotations

from pathlib import Path

from benchmarks.contact import markdown_section as contact_section
from benchmarks.goals import goals
from benchmarks.hardware import markdown_section as hardware_section
from kernel_drake.outputs import OutputDirectory, markdown_table, write_file, write_json


def _cells(text: str) -> list[str]:
    """The cells of one table row written as "a | b | c" (no cell of these tables contains " | ")."""
    return text.split(" | ")


def _rows(template: str, records, **derived) -> list[list[str]]:
    """One row per record: `template` ("{a:.1f} | {b}") formatted with the record's fields and the
    `derived` ones (name: function of the record)."""
    return [_cells(template.format(**r, **{name: f(r) for name, f in derived.items()})) for r in records]


def _paragraphs(*parts: str) -> str:
    """Markdown blocks (text, lists, tables) separated by blank lines."""
    return "\n\n".join(part for part in parts if part)


REFERENCE_TEXT = (
    "Reference: the same plant, PidController (kp = Ī·ω², kd = Ī·2ζω) + InverseDynamics "
    "(kGravityCompensation) through an Adder, ZeroOrderHold at the servo period, TrajectorySource of our "
    "logged x_desired, same integrator and start (`benchmarks.reference`). **The push in the reference comes "
    "from our Python `PushSource`** (no C++ system makes a time-varying ExternallyAppliedSpatialForce); the "
    "“ref, no push” column is pure C++. The reference has no eq. (7) corrections, no force sensor or feedforward, "
    "no monitors and one logger (ours: {loggers} loggers); max |Δq| says how close it tracks to ours. "
    "PidController + InverseDynamics rather than InverseDynamicsController: the latter is a computed-torque "
    "law, M(q)(q̈_d + kp·e + kd·ė) + C(q, v)v − τ_g, a full inverse dynamics per evaluation with coupled, "
    "state-dependent gains; ours (eq. 8) is a diagonal, constant-Ī PD plus gravity, which is exactly "
    "PidController(Ī·ω², 0, Ī·2ζω) + gravity compensation."
)
SENSOR_REFERENCES_TEXT = (
    "The third reference adds what only our diagram computes and no Python is needed for: a C++ "
    "ZeroOrderHold of the plant's reaction forces at the sensor period (“ref + sensor physics”), i.e. the "
    "forward and inverse dynamics pass per sample that a physics-based force sensor needs. It separates the "
    "cost of the sensor's physics from the cost of doing the rest in Python. The fourth puts our Python "
    "ForceSensorModel itself into the reference (“ref + our sensor”, its reading feeding nothing): the least "
    "that any diagram keeping our sensor can cost, whatever the servo, source and monitors are made of."
)
KERNEL_UPDATE_LABELS = (
    ("kernel_update", "kernel update as the source does it: `KernelSolver(7, [6])(jacobian(arm, q))`"),
    ("checked_kernel_update", "checked one-shot call: `kernel_direction_from_jacobian(jacobian(arm, q), [6])`"),
    ("jacobian", "`jacobian(arm, q)` alone"),
    ("solve_given_jacobian", "`kernel_direction_from_jacobian(J, [6])` alone"),
    ("law_direction", "`LinearKernelLaw.direction` (one re-anchoring's direction: + SVD σ_min, the checks)"),
    ("sensibility_svd_eigen", "`sensibility(arm, q)` (SVD + eigen, contrast)"),
)
# The deviation columns of the accuracy table: of the motion, then of the sensor reading.
MOTION_KEYS = ("max_abs_dq_rad", "max_abs_d_orientation_error_rad", "max_abs_d_position_m")
SENSOR_KEYS = ("max_abs_d_sensor_torque_Nm", "max_abs_d_sensor_force_N")
PAPER_HEADER = _cells(
    "scenario | build (ms) | ours (s) | RTF | steps / deriv. evals | ref, PushSource (s) | ref, no push (s) | "
    "ref + sensor physics (s) | ref + our sensor (s) | ref steps / evals | ours / ref (push) | "
    "ours / ref (no push) | ours / ref + sensor physics | ref + our sensor / ref (push) | max |q_ours − q_ref| (rad)"
)
CALLS_HEADER = _cells(
    "scenario | kernel_source | servo | force_sensor | pushes | monitor.measured | monitor.theoretical | "
    "all Python calls / s | after the run (pose errors from the logs) | reference: PushSource"
)
HOT_HEADER = _cells("function | ncalls | tottime (s) | cumtime (s)")
HOT_ROW = "`{function}` | {ncalls} | {tottime_s:.3f} | {cumtime_s:.3f}"
ENTRY_POINTS_HEADER = _cells("entry point | calls / sim s | µs per call | s per run | share of the run")
ENTRY_POINTS_ROW = "`{entry_point}` | {calls_per_sim_s:.0f} | {us_per_call:.1f} | {s_per_run:.3f} | {percent:.0f} %"
KERNEL_UPDATE_HEADER = _cells("what | median (µs) | p25–p75 (µs)")
REANCHORING_HEADER = _cells(
    "anchor | period (s) | re-anchoring events | anchors | final status | wall (s) | steps | extra steps"
)
REANCHORING_ROW = (
    "{anchor} | {period_s:g} | {reanchoring_events} | {anchors} | {final_status} | {wall} | {steps} | {extra_steps}"
)
JOINTS_HEADER = _cells(
    "n | σ_min at start | kernel update (µs) | build (ms) | 1 s scenario (s) | RTF | steps | anchors | status"
)
JOINTS_ROW = (
    "{n} | {start_sigma_min:.3f} | {kernel_update_us:.1f} | {build_ms:.1f} | {wall} | {real_time_factor:.1f} | "
    "{steps} | {anchors} | {final_status}"
)
ACCURACY_HEADER = _cells(
    "integrator | wall (s) | steps / evals | max |Δq| (rad) | max |Δ orientation error| (rad) | "
    "max |Δ position| (m) | max |Δ sensor torque| (N·m) | max |Δ sensor force| (N)"
)


def _seconds(timing: dict) -> str:
    """Median (fastest) wall time of timed runs."""
    return f"{timing['wall_s_median']:.3f} ({timing['wall_s_min']:.3f})"


def _ratio(row: dict, key: str) -> str:
    return f"{row[key]:.1f}× ({row[key + '_min']:.1f}×)"


def _header(meta: dict) -> str:
    quick = " (--quick: fewer than the full run's 5)" if meta["quick"] else ""
    return _paragraphs(
        f"# Benchmark ({'quick' if meta['quick'] else 'full'} run)",
        f"{meta['date']}, Drake {meta['drake']}, Python {meta['python']}, {meta['cpus']} CPU(s), "
        f"commit {meta['commit']}, load average {meta['load_average_at_start'][0]:.2f} at the start and "
        f"{meta['load_average_at_end'][0]:.2f} at the end (1 min; above ~0.1 something else shared the CPUs). "
        f"Wall times: median of {meta['timed_runs']} timed run(s) after one warm-up{quick}; "
        f"total {meta['wall_s']:.0f} s.",
    )


def _paper_row(r: dict) -> list[str]:
    o, rp = r["ours"], r["reference_push"]
    push = _seconds(rp) if r["pushes"] else f"{_seconds(rp)}, no push in scenario"
    return _cells(
        f"{r['scenario']} | {r['build']['build_s_median'] * 1e3:.1f} | {_seconds(o)} | {o['real_time_factor']:.1f} | "
        f"{o['steps']} / {o['derivative_evaluations']} | {push} | {_seconds(r['reference_no_push'])} | "
        f"{_seconds(r['reference_sensor'])} | {_seconds(r['reference_python_sensor'])} | "
        f"{rp['steps']} / {rp['derivative_evaluations']} | {_ratio(r, 'ours_over_reference_push')} | "
        f"{_ratio(r, 'ours_over_reference_no_push')} | {_ratio(r, 'ours_over_reference_sensor')} | "
        f"{r['python_sensor_over_reference_push']:.1f}× | {rp['max_abs_q_minus_ours_rad']:.1e}"
    )


def _paper_section(scenarios: list) -> str:
    first = scenarios[0]
    return _paragraphs(
        "## 1–2. Paper scenarios: ours against an all-C++ reference diagram",
        REFERENCE_TEXT.format(loggers=max(r["loggers"] for r in scenarios)),
        "Times: median (fastest) of the timed runs; ratios: of the medians (of the fastest runs).",
        SENSOR_REFERENCES_TEXT,
        markdown_table(PAPER_HEADER, [_paper_row(r) for r in scenarios]),
        f"Integrator (all): {first['integrator']}; reference build "
        f"{first['reference_push']['build_s_median'] * 1e3:.1f} ms.",
    )


def _calls_row(r: dict) -> list[str]:
    pc = r["python_calls"]
    systems, instances = pc["systems"], pc["per_instance_calls_per_sim_s"]
    by_system = [
        f"{systems[s]['calls_per_sim_s']:.0f}" if s in systems else "0"
        for s in ("kernel_source", "servo", "force_sensor", "pushes")
    ]
    by_instance = [f"{instances.get(f'monitor.{kind}', 0):.0f}" for kind in ("measured", "theoretical")]
    reference = r["reference_push"].get("python_calls_per_sim_s", {}).get("pushes", 0.0)
    after = f"{pc['after_run_calls_per_sim_s']:.0f}" if "after_run_calls_per_sim_s" in pc else "—"
    return [
        r["scenario"],
        *by_system,
        *by_instance,
        f"{pc['all_python_calls_per_sim_s']:.0f}",
        after,
        f"{reference:.0f}",
    ]


def _python_calls_section(scenarios: list) -> str:
    frontal = next(r for r in scenarios if r["scenario"] == "paper_frontal_push")["python_calls"]
    methods = [
        f"* {system}: " + ", ".join(f"`{m}` {c:.0f}" for m, c in block["methods_per_sim_s"].items())
        for system, block in frontal["systems"].items()
    ]
    return _paragraphs(
        "### Python calls per simulated second (cProfile ncalls of the methods Drake calls, untimed run)",
        markdown_table(CALLS_HEADER, [_calls_row(r) for r in scenarios]),
        "Per method (paper_frontal_push, calls per simulated second):",
        "\n".join(methods),
        "Hottest of our functions by own time under cProfile (paper_frontal_push, profiled run):",
        markdown_table(HOT_HEADER, _rows(HOT_ROW, frontal["hot_functions"][:8])),
    )


def _where_time_goes(w: dict) -> str:
    rows = _rows(ENTRY_POINTS_ROW, w["rows"], percent=lambda e: 100 * e["fraction_of_wall"])
    rest = f"{100 * w['rest_s'] / w['wall_s']:.0f} %"
    rows.append(("rest: Drake's C++ (plant, integrator, events, loggers)", "", "", f"{w['rest_s']:.3f}", rest))
    return _paragraphs(
        f"Where the wall time goes ({w['scenario']}, one run of {w['wall_s']:.3f} s with a timer around "
        "every entry point Drake calls; exclusive times, C++ work an entry point triggers included in it; "
        "see `benchmarks.profiling.entry_point_wall_times`):",
        markdown_table(ENTRY_POINTS_HEADER, rows),
    )


def _where_time_goes_section(scenarios: list) -> str:
    return _paragraphs(*(_where_time_goes(r["where_time_goes"]) for r in scenarios if r.get("where_time_goes")))


def _kernel_update_section(k: dict) -> str:
    rows = [
        (label, f"{k[key]['median_us']:.1f}", f"{k[key]['p25_us']:.1f}–{k[key]['p75_us']:.1f}")
        for key, label in KERNEL_UPDATE_LABELS
        if key in k
    ]
    return _paragraphs(
        "## 3. One kernel update from Python (paper arm, random configurations)",
        f"{k['configurations']} configurations uniform in 90 % of the joint ranges; one call each.",
        markdown_table(KERNEL_UPDATE_HEADER, rows),
    )


def _reproduce_section(rp: dict) -> str:
    if rp["returncode"] is None:
        outcome = "skipped (--no-reproduce)."
    elif rp["script_reported_s"] is None:
        outcome = f"{rp['wall_s']:.1f} s (exit {rp['returncode']}); the script itself reports nothing."
    else:
        outcome = (
            f"{rp['wall_s']:.1f} s (exit {rp['returncode']}); the script itself reports "
            f"{rp['script_reported_s']:.1f} s, so interpreter start-up and imports take "
            f"{rp['startup_and_imports_s']:.1f} s."
        )
    return _paragraphs("## 4. `python -m kernel_drake reproduce --out <tmp>` end to end", outcome)


def _reanchoring_section(sc: dict) -> str:
    fits = [
        f"* {anchor}: wall = {fit['intercept']:.3f} s + {fit['us_per_reanchoring']:.1f} µs × events, "
        f"R² = {fit['r2']:.4f}, max relative residual {fit['max_relative_residual'] * 100:.1f} % → "
        + ("linear in the number of re-anchorings." if fit["linear"] else "NOT linear (R² < 0.99).")
        for anchor, fit in sc["fits"].items()
    ]
    return _paragraphs(
        "## 5. Scaling",
        f"### With the re-anchoring rate ({sc['scenario']}, 3 s)",
        "Wall: median (fastest) of the timed runs; the fits use the fastest.",
        markdown_table(REANCHORING_HEADER, _rows(REANCHORING_ROW, sc["rows"], wall=_seconds)),
        "Extra steps: beyond duration / servo period. They are zero-length steps (~1e-18 s) between a "
        "re-anchoring event and a servo/sensor sample that should coincide but whose times k·period and "
        "m·servo_period differ in the last bits (all events have offset 0); each costs derivative evaluations.",
        "\n".join(fits),
    )


def _joints_section(sj: dict) -> str:
    rows = _rows(JOINTS_ROW, sj["rows"], wall=_seconds, build_ms=lambda r: r["build_s"] * 1e3)
    fits = [
        f"* {what} ∝ n^{fit['exponent']:.2f} (log-log fit over n = 7…12) → "
        + ("at most quadratic in n." if fit["at_most_quadratic"] else "MORE than quadratic in n.")
        + " (Over a range this narrow the fixed per-call cost dominates; the exponent is an upper bound "
        "of what n adds, not an asymptote.)"
        for what, fit in sj["fits"].items()
    ]
    return _paragraphs(
        f"### With the number of joints n ({sj['scenario']})",
        "1 s scenario: median (fastest) wall time; the fit of the wall time uses the fastest.",
        markdown_table(JOINTS_HEADER, rows),
        "\n".join(fits),
    )


def _accuracy_section(acc: dict) -> str:
    rows = [
        (
            r["integrator"],
            f"{r['wall_s']:.3f}",
            f"{r['steps']} / {r['derivative_evaluations']}",
            *(f"{r[key]:.1e}" if key in r else "—" for key in MOTION_KEYS + SENSOR_KEYS),
        )
        for r in acc["rows"]
    ]
    return _paragraphs(
        f"## 6. Accuracy beside speed ({acc['scenario']}, {acc['duration_s']:g} s, compared {acc['compared_at']})",
        markdown_table(ACCURACY_HEADER, rows),
    )


STUDY_HEADER = _cells("how | wall (s) | × serial | scaling efficiency")
STUDY_GOALS = (0.6, 0.05)  # a study on 2 workers within 0.6× the serial time; overhead within 5 % of a point


def _study_section(st: dict | None) -> str:
    if not st:
        return ""
    n, w, serial = st["points"], st["workers"], st["serial_s"]
    rows = [
        ("serial: `run_point` one after another, in one process", f"{serial:.2f}", "1.00", "—"),
        (f"{w} workers, a LocalCluster started and closed with the study", f"{st['cold_s']:.2f}",
         f"{st['cold_over_serial']:.2f}", f"{100 * st['efficiency_cold']:.0f} %"),
        (f"{w} workers, a cluster already running (warmed; the faster of two runs)", f"{st['warm_s']:.2f}",
         f"{st['warm_over_serial']:.2f}",
         f"{100 * st['efficiency_warm']:.0f} %"),
    ]  # fmt: skip
    if "plain_s" in st:
        rows.append((f"bound: the same points on {w} plain processes (no scheduler, no store, warmed)",
                     f"{st['plain_s']:.2f}", f"{st['plain_over_serial']:.2f}",
                     f"{100 * serial / (w * st['plain_s']):.0f} %"))  # fmt: skip
    met = lambda ok: "met" if ok else "NOT met"  # noqa: E731
    ratio, fraction = STUDY_GOALS
    return _paragraphs(
        f"## 7. Studies on Dask ({n} points of {st['scenario']}, {w} workers)",
        markdown_table(STUDY_HEADER, rows),
        f"A point takes {st['point_wall_s_median']:.3f} s (median) alone, "
        f"{st.get('point_wall_s_median_on_workers', float('nan')):.3f} s on a worker while the others run one too "
        "(what the cores give at once bounds the efficiency); resolving a point in the client "
        f"(overrides applied, validated, hashed) {st['expand_ms_per_point']:.1f} ms. Scaling efficiency = serial / "
        f"(workers × wall). The per-point overhead — scheduling, serialisation, writing the point file, the client's "
        f"resolution — measured on the {st['tiny_points']} kinematic points of the start-posture sensitivity "
        f"({st['tiny_point_ms_median']:.1f} ms of work each) on the warm cluster, (workers × wall − Σ point times) / "
        f"points: {st['overhead_ms_per_point']:.1f} ms, {100 * st['overhead_fraction_of_paper_scenario']:.1f} % of "
        f"a 3 s paper scenario (on the {n} paper points it is {st['overhead_ms_per_point_warm']:.0f} ms, which also "
        "counts the idle worker at the end of the study).",
        f"Goals: ≤ {ratio}× serial on {w} workers: {met(st['cold_over_serial'] <= ratio)} with the cluster's start, "
        f"{met(st['warm_over_serial'] <= ratio)} warm; overhead ≤ {100 * fraction:.0f} % of a paper scenario: "
        f"{met(st['overhead_fraction_of_paper_scenario'] <= fraction)}. Starting a LocalCluster and importing "
        f"Drake in its workers is a fixed {st['cold_s'] - st['warm_s']:.1f} s, whatever the number of points. "
        f"Load average (1 min) at the end: {st['load_average'][0]:.2f}.",
    )


GOALS_HEADER = _cells("goal | measured | met")
HELD_HEADER = _cells(
    "scenario | max |Δq| (rad) | max |Δ orientation error| (rad) | max |Δ deviation| (rad) | max |Δ position| (m) | "
    "max |Δ sensor force| (N) | CPU held (s) | CPU continuous (s)"
)
HELD_ROW = (
    "{scenario} | {max_abs_dq_rad:.1e} | {max_abs_d_orientation_error_rad:.1e} | {max_abs_d_deviation_rad:.1e} | "
    "{max_abs_d_position_m:.1e} | {max_abs_d_sensor_force_N:.1e} | {cpu_s_held:.3f} | {cpu_s_continuous:.3f}"
)
PLANT_HEADER = _cells(
    "plant | max |Δq| (rad) | max |Δ orientation error| (rad) | max |Δ position| (m) | CPU ours (s) | CPU reference (s)"
)
PLANT_ROW = (
    "{plant} | {max_abs_dq_rad:.1e} | {max_abs_d_orientation_error_rad:.1e} | {max_abs_d_position_m:.1e} | "
    "{cpu_s_ours:.3f} | {cpu_s_reference:.3f}"
)


EXACT_HEADER = _cells("servo | max |Δq| from continuous z (rad) | max |Δq| against RK5 (rad) | wall (s) | CPU (s)")
EXACT_ROW = "{servo} | {max_abs_dq_from_continuous_z_rad:.1e} | {max_abs_dq_rad:.1e} | {wall_s:.3f} | {cpu_s:.3f}"


def _levers_section(levers: dict | None) -> str:
    if not levers:
        return ""
    return _paragraphs(
        "## 9. Arrangements measured and not kept (`benchmarks.levers`)",
        "The push held per servo sample (each push at its mean over the sample, from abstract state: no Python at "
        "the derivative evaluations) against the continuous push (max |Δ| over the log samples; CPU times of "
        "interleaved runs):",
        markdown_table(HELD_HEADER, _rows(HELD_ROW, levers["held_pushes"])),
        "A discrete plant at the servo period against the continuous one (frontal push; accuracy against RK5 at "
        "1e-10 with the continuous plant; CPU times of ours and of the reference without the push, interleaved):",
        markdown_table(PLANT_HEADER, _rows(PLANT_ROW, levers["discrete_plant"])),
        "The servo's eq. (7) solved exactly per sample by one discrete AffineSystem (no continuous z, 7 systems "
        "instead of 15) against the design's servo, z continuous (frontal push; wall and CPU times interleaved):",
        markdown_table(EXACT_HEADER, _rows(EXACT_ROW, levers.get("exact_corrections", []))),
    )


def _goals_section(result: dict) -> str:
    rows = [(g["goal"], g["measured"], "met" if g["met"] else "NOT met") for g in goals(result)]
    return _paragraphs(
        "## Goals (measured side by side in this run, `benchmarks.goals`)",
        markdown_table(GOALS_HEADER, rows),
        "Ours includes the work a run leaves for after the simulation (the monitors' pose errors from "
        "the logs); the Python calls are those during the simulation (sections 1–2).",
    )


FLOOR_HEADER = _cells(
    "scenario | ours (s) | floor (s) | ours / floor | ours / floor, CPU | floor / ref (push) | ours / ref (push)"
)
FLOOR_TEXT = (
    "The floor this design allows: the all-C++ reference (PidController + InverseDynamics gravity "
    "compensation + ZeroOrderHold at the servo period, the same continuous plant, integrator and "
    "PushSource where the scenario pushes) plus the minimal Python sensor "
    "(`benchmarks.reference.MinimalSensor`: one discrete update per sample that evaluates the plant's "
    "reaction forces and copies one joint's wrench into its state, logged), timed interleaved with ours. "
    "Times: median (fastest) wall time of the timed runs; ratios of the medians (of the fastest)."
)


def _floor_section(scenarios: list, meta: dict) -> str:
    rows = [
        _cells(
            f"{r['scenario']} | {_seconds(r['ours'])} | {_seconds(r['floor'])} | {_ratio(r, 'ours_over_floor')} | "
            f"{r['ours_over_floor_cpu']:.2f}× | {r['floor_over_reference_push']:.2f}× | "
            f"{_ratio(r, 'ours_over_reference_push')}"
        )
        for r in scenarios
        if "floor" in r
    ]
    if not rows:
        return ""
    load = meta["load_average_at_start"][0], meta["load_average_at_end"][0]
    return _paragraphs(
        "## Ours against the floor",
        FLOOR_TEXT,
        markdown_table(FLOOR_HEADER, rows),
        f"Load average (1 min) {load[0]:.2f} at the start, {load[1]:.2f} at the end of the run.",
    )


SYSTEM_PROFILE_HEADER = _cells("part | measured by | calls / sim s | µs per call | s per run | share of the whole")
SYSTEM_PROFILE_TEXT = (
    "What each system of the diagram costs in one run (`benchmarks.system_profile`): our Python systems by "
    "exclusive timers around the entry points Drake calls (a row includes the C++ work it triggers: the "
    "sensor's sample evaluates the plant's reaction forces, which the floor's minimal sensor pays too); the "
    "C++ systems by removing or replacing one at a time (interleaved medians against the full diagram); the "
    "plant and integrator alone; the rest by difference. The rows sum to the instrumented run's wall time."
)


def _system_profile(p: dict) -> str:
    rows = [
        _cells(
            f"{r['part']} | {r['how']} | {r['calls_per_sim_s']:.0f} | {r['us_per_call']:.1f} | "
            f"{r['s_per_run']:.3f} | {100 * r['s_per_run'] / p['whole_s']:.0f} %"
            if "calls_per_sim_s" in r
            else f"{r['part']} | {r['how']} | – | – | {r['s_per_run']:.3f} | {100 * r['s_per_run'] / p['whole_s']:.0f} %"
        )
        for r in p["rows"]
    ]
    return _paragraphs(
        f"### {p['scenario']} ({p['duration_s']:g} s simulated, medians of {p['reps']}, "
        f"load {p['load_average'][0]:.2f})",
        markdown_table(SYSTEM_PROFILE_HEADER, rows),
        f"Whole (uninstrumented, the simulation and the pose errors after it): {p['whole_s']:.3f} s; the rows sum "
        f"to {p['instrumented_s']:.3f} s ({100 * p['sum_over_whole']:.0f} % of the whole); measured directly "
        f"(timers and removals, without the difference row): {p['measured_s']:.3f} s "
        f"({100 * p['measured_over_whole']:.0f} %).",
        _beyond_minimal(p),
    )


def _beyond_minimal(p: dict) -> str:
    """The sensor's work beyond the minimal sensor's, and our diagram with the minimal sample."""
    if "sensor_beyond_minimal_s" not in p:
        return ""
    return (
        f"Inside the sensor's row: its sample's tare, Jacobian and feedforward cost "
        f"{p['sensor_beyond_minimal_s']:.3f} s ({100 * p['sensor_beyond_minimal_s'] / p['whole_s']:.0f} % of the "
        f"whole); our diagram with the sample reduced to the floor's minimal sensor's (`MinimalSampleSensor`) "
        f"takes {p['with_minimal_sample_s']:.3f} s. One leaf system more (of {p['leaves']}) costs "
        f"{1e3 * p['per_leaf_s']:.1f} ms of Drake's bookkeeping a run (ten ConstantVectorSources added)."
    )


def system_profile_section(profiles: list | None) -> str:
    """The per-system profile section (`benchmarks.system_profile`), or "" without one."""
    if not profiles:
        return ""
    return _paragraphs("## Per-system profile", SYSTEM_PROFILE_TEXT, *(_system_profile(p) for p in profiles))


def markdown(result: dict) -> str:
    """benchmark.md: every section, in the order of the measurements (the goals first)."""
    scenarios, scaling = result["paper_scenarios"], result["scaling"]
    return (
        _paragraphs(
            _header(result["meta"]),
            _goals_section(result),
            _floor_section(scenarios, result["meta"]),
            system_profile_section(result.get("system_profile")),
            _paper_section(scenarios),
            _python_calls_section(scenarios),
            _where_time_goes_section(scenarios),
            _kernel_update_section(result["kernel_update"]),
            _reproduce_section(result["reproduce_paper"]),
            _reanchoring_section(scaling["reanchoring"]),
            _joints_section(scaling["joints"]),
            _accuracy_section(result["accuracy"]),
            _study_section(result.get("study")),
            _levers_section(result.get("levers")),
            hardware_section(result.get("hardware")),
            contact_section(result.get("contact")),
        )
        + "\n"
    )


def write(result: dict, out_dir, text: str | None = None) -> tuple[Path, Path]:
    """Write benchmark.json and benchmark.md (`text`, default markdown(result)) into out_dir; their paths."""
    out = Path(out_dir)
    text = markdown(result) if text is None else text
    with OutputDirectory(out) as staging:
        write_json(staging / "benchmark.json", result)
        write_file(staging / "benchmark.md", lambda p: p.write_text(text))
    return out / "benchmark.json", out / "benchmark.md"
