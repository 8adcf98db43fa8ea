"""Drilling through layers of varying density with the tool held steady (the paper's application;
docs/drilling.md): every drilling scenario (diagrams/drill_*.yaml, one per method ×
hardware; a new variant is a new file) simulated, its thrust and torque, tool-axis tilt and
lateral tip deviation against depth, the breakthrough of the last layer and the plunge after it;
and the feed's orientation drift against the re-anchoring period T.

Writes into --out (default out/drill/): drill.md (the table and the goals), drill.json (`rows`,
one per method × hardware: method, hardware, max_lateral_mm, max_tilt_mrad, plunge_mm,
max_thrust_N, and more; `drift`), drill_forces.png, drill_deviation.png, drill_breakthrough.png
(ideal hardware; drill_forces_<hardware>.png etc. for each other hardware, e.g. realistic),
drill_drift.png and drill_<method>.html, the recording of --record (default: kernel, ideal).

The scenarios run on the study engine (Dask: a LocalCluster of --workers processes, default one per
core, or the running scheduler at --scheduler tcp://HOST:PORT), the study's progress display
while they run (`drill: 3/9 scenarios (33 %), 0 failed, 6 remaining, ETA 95 s`); then the report
and, last, one line naming the output folder and what it holds. Exit 2 (one line, nothing run or written): a scenario
that is not a drilling run (no drilling layers, or it ends before the feed starts); exit 3 (one line): a run
stopped early, the outputs written with what it reached ("–" / null where it did not get that far).
"""

import itertools
import math
import sys
import time
from pathlib import Path

from kernel_drake.apps.cli import (
    EXIT_RUN_FAILED,
    ArgumentParser,
    add_cluster_arguments,
    add_json_argument,
    add_scenario_set_arguments,
    check_cluster_arguments,
    json_result,
    run_guarded,
)
from kernel_drake.apps.launch import lazy
from kernel_drake.config import attached, scenario_error
from kernel_drake.data import DIAGRAMS_DIR, scenario_file
from kernel_drake.outputs import OutputDirectory, write_json, wrote_line
from kernel_drake.sim.scenario import load_scenario

drilling = lazy("kernel_drake.experiments.drilling")
arms = lazy("kernel_drake.robot.arm")
scenario_set = lazy("kernel_drake.studies.scenario_set")
figures = lazy("kernel_drake.viz.drilling")

DRIFT_PERIODS_S = (0.1, 0.05, 0.01)
# The drift runs: (label, kernel rates replacing the scenario's; None: the scenario's own).
DRIFT_CASES = (("feed alone (ω = 0)", [0.0]), ("feed + kernel self-motion", None))
GOALS = {"max_lateral_mm": 0.5, "max_tilt_mrad": 5.0, "plunge_mm": 2.0}
BASE = ("kernel", "ideal")  # the row whose scenario gives the layer table, the shading and the drift runs


def scenario_files() -> list[Path]:
    """The shipped drilling scenarios, diagrams/drill_*.yaml."""
    return sorted(DIAGRAMS_DIR.glob("drill_*.yaml"))


def rounded(value, digits: int = 3) -> str:
    """`value` to `digits` significant digits, without an exponent (0.0031075 → "0.00311"); "–" for None or NaN."""
    if value is None or not math.isfinite(value):
        return "–"
    if value == 0:
        return "0"
    decimals = max(0, digits - 1 - math.floor(math.log10(abs(value))))
    return f"{value:.{decimals}f}"


def duration(seconds: float) -> str:
    """A duration a person reads: "14.8 s", "1 min 30 s"."""
    if seconds < 60.0:
        return f"{rounded(seconds, 3) if seconds < 10.0 else f'{seconds:.0f}'} s"
    minutes, rest = divmod(round(seconds), 60)
    return f"{minutes} min {rest} s" if minutes < 60 else f"{minutes // 60} h {minutes % 60} min"


def check_drilling_run(scenario) -> None:
    """Raise ScenarioError unless `scenario` is a drilling run: it has drilling layers and lasts into the feed."""
    d = scenario.drilling
    if not d.enabled:
        raise scenario_error("drilling.layers", "not a drilling run: the scenario has no drilling section or no layers")
    if scenario.duration_s <= d.feed_start_s:
        raise scenario_error("duration_s", f"the run ends at {scenario.duration_s:g} s, before the feed starts "
                                           f"(drilling.feed_start_s = {d.feed_start_s:g} s)")  # fmt: skip


def _load_all(paths, overrides) -> list[tuple[Path, object]]:
    """Every scenario loaded and checked before any runs (one error line naming the file)."""
    loaded = []
    for path in paths:
        scenario = load_scenario(path, overrides=overrides)
        with attached(path):
            check_drilling_run(scenario)
        loaded.append((path, scenario))
    return loaded


def _simulate_all(loaded, overrides, *, workers=None, scheduler=None, log=print) -> list[dict]:
    """Every scenario as a study point (`run_scenarios`: the study engine's progress, --workers,
    --scheduler); one result per scenario in the order of `loaded`."""
    points = scenario_set.run_scenarios(loaded, drilling.DRILL, overrides=overrides, workers=workers,
                                        scheduler=scheduler, label="drill", log=log)  # fmt: skip
    results = []
    for (path, scenario), point in zip(loaded, points):
        method, hardware = drilling.method_and_hardware(scenario)
        summary, arrays = point["record"]["summary"], point["arrays"]
        stopped = summary["stats"]["stopped_early"]
        results.append({"method": method, "hardware": hardware, "scenario": scenario, "run": arrays["run"],
                        "path": path, "profile": arrays["profile"], "metrics": summary["metrics"],
                        "wall_s": summary["wall_s"], "stopped_early": stopped["reason"] if stopped else None})  # fmt: skip
    return results


def _best(rows, hardware="ideal") -> dict | None:
    """The row on `hardware` with the smallest lateral deviation (then tilt); a run without them comes last."""
    group = [r for r in rows if r["hardware"] == hardware]
    return min(group, key=lambda r: (_known(r["max_lateral_mm"]), _known(r["max_tilt_mrad"]))) if group else None


def _known(value) -> float:
    return math.inf if value is None else value


def _by_hardware(items) -> dict:
    """{hardware: its items}, ideal first, then the others in the order they come."""
    hardware = sorted(dict.fromkeys(i["hardware"] for i in items), key=lambda h: h != "ideal")
    return {h: [i for i in items if i["hardware"] == h] for h in hardware}


COLUMNS = (("max lateral (mm)", "max_lateral_mm"), ("max tilt (mrad)", "max_tilt_mrad"),
           ("max thrust (N)", "max_thrust_N"), ("max torque (N·mm)", "max_torque_Nmm"), ("max lag (mm)", "max_lag_mm"),
           ("min torque margin", "min_torque_margin"),
           ("breakthrough (s)", "breakthrough_s"), ("plunge (mm)", "plunge_mm"), ("jump (mm)", "jump_mm"),
           ("overshoot (mm)", "overshoot_mm"), ("wall (s)", "wall_s"))  # fmt: skip


def _table(rows, base, drift) -> str:
    lines = ["# Drilling through cortical – cancellous – cortical bone (kernel_drake.apps.drill)", "",
             "| method | hardware | " + " | ".join(label for label, _ in COLUMNS) + " |",
             "|---|---|" + "---|" * len(COLUMNS)]  # fmt: skip
    for r in rows:
        lines.append(f"| {r['method']} | {r['hardware']} | " + " | ".join(rounded(r[key]) for _, key in COLUMNS) + " |")
    stopped = [f"{r['method']} ({r['hardware']}): {r['stopped_early']}" for r in rows if r["stopped_early"]]
    if stopped:
        lines += ["", "Stopped early (its figures up to then; – where the run did not get that far): "
                  + "; ".join(stopped) + "."]  # fmt: skip
    lines += ["", "Thrust per layer (front in the middle half of the layer) against the law at the commanded feed "
              f"({base['method']}, {base['hardware']} hardware; –: the front did not get there):", "",
              "| layer | material | thrust (N) | law (N) |", "|---|---|---|---|"]  # fmt: skip
    lines += [f"| {x['layer']} | {x['material']} | {rounded(x['thrust_N'])} | {rounded(x['law_thrust_N'])} |"
              for x in base["layers"]]  # fmt: skip
    lines += ["", "The feed's orientation drift (max theoretical orientation error, planned anchors) against T:", "",
              "| case | " + " | ".join(f"T = {T:g} s" for T in DRIFT_PERIODS_S) + " |",
              "|---|" + "---|" * len(DRIFT_PERIODS_S)]  # fmt: skip
    for label, cases in drift.items():
        lines.append(f"| {label} | " + " | ".join(f"{rounded(1e3 * c['max_orientation_rad'])} mrad" for c in cases)
                     + " |")  # fmt: skip
    return "\n".join(lines) + "\n"


def _goal(key, limit, hardware, group) -> str:
    """One sentence: whether the best run on `hardware` meets `key` ≤ `limit`, and which runs do."""
    unit, best = key.rsplit("_", 1)[1], _best(group, hardware)
    value = "not reached" if best[key] is None else f"{rounded(best[key])} {unit}"
    verdict = "met" if best[key] is not None and best[key] <= limit else "NOT met"
    met = [r["method"] for r in group if r[key] is not None and r[key] <= limit]
    missed = [r["method"] for r in group if r[key] is None or r[key] > limit]
    if not missed:
        others = "every run meets it" if len(group) > 1 else "it is the only run"
    elif not met:
        others = "no run meets it"
    else:
        others = f"met by {', '.join(met)}, not by {', '.join(missed)}"
    return (f"* {key} ≤ {limit:g} {unit}: {verdict} by the best run ({hardware} hardware: {best['method']}, "
            f"{value}); {others}.")  # fmt: skip


def _goals(rows, drift) -> list[str]:
    lines = ["", "## Goals", ""]
    for hardware, group in _by_hardware(rows).items():
        lines += [_goal(key, limit, hardware, group) for key, limit in GOALS.items()]
    for label, cases in drift.items():
        falling = all(b["max_orientation_rad"] < a["max_orientation_rad"] for a, b in itertools.pairwise(cases))
        lines.append(f"* The drift falls as T falls ({label}): {'yes' if falling else 'NO'}.")
    return lines


def _plots(results, base, staging) -> None:
    """The figures per hardware: drill_<figure>.png (ideal), drill_<figure>_<hardware>.png (the others)."""
    for hardware, group in _by_hardware(results).items():
        suffix = "" if hardware == "ideal" else f"_{hardware}"
        figures.plot_forces(group, base, staging / f"drill_forces{suffix}.png", hardware=hardware)
        figures.plot_deviation(group, base, staging / f"drill_deviation{suffix}.png", hardware=hardware)
        figures.plot_breakthrough(group, staging / f"drill_breakthrough{suffix}.png", hardware=hardware)


def run(*, out_dir="out/drill", paths=None, overrides=(), record="kernel", workers=None, scheduler=None,
        log=print) -> dict:  # fmt: skip
    """Simulate the drilling scenarios (on the study engine: a LocalCluster of `workers`, or the
    scheduler at `scheduler`) and write the outputs, the lines to `log`; returns drill.json's content. Every scenario is
    loaded and checked (`check_drilling_run`) before any runs; a run that stops early is reported with what it
    reached (its row's `stopped_early` says why)."""
    loaded = _load_all([scenario_file(p) for p in paths] if paths else scenario_files(), list(overrides))
    simulated = _simulate_all(loaded, list(overrides), workers=workers, scheduler=scheduler, log=log)
    results = [r for group in _by_hardware(simulated).values() for r in group]
    rows = [{"method": r["method"], "hardware": r["hardware"], "scenario": str(r["path"]), "wall_s": r["wall_s"],
             "stopped_early": r["stopped_early"], **r["metrics"]} for r in results]  # fmt: skip
    first = next((i for i, r in enumerate(rows) if (r["method"], r["hardware"]) == BASE), 0)  # layers, drift
    base = results[first]["scenario"]
    start = time.perf_counter()
    drift = {label: drilling.feed_drift(base, DRIFT_PERIODS_S, rate_rad_per_s=rates) for label, rates in DRIFT_CASES}
    log(f"drift against T: {len(DRIFT_CASES) * len(DRIFT_PERIODS_S)} runs of the feed source, "
        f"{duration(time.perf_counter() - start)}")  # fmt: skip
    summary = {"rows": rows, "drift": drift, "drift_scenario": str(results[first]["path"])}
    text = _table(rows, rows[first], drift) + "\n".join(_goals(rows, drift)) + "\n"
    with OutputDirectory(out_dir) as staging:
        write_json(staging / "drill.json", summary)
        (staging / "drill.md").write_text(text)
        _plots(results, base, staging)
        figures.plot_drift(drift, staging / "drill_drift.png")
        for r in results:
            if r["method"] == record and r["hardware"] == "ideal":
                arm = arms.load_arm(**r["scenario"].arm.model_arguments())
                figures.write_drill_recording(staging / f"drill_{record}.html", r["run"], r["scenario"], arm=arm)
        written = [f.name for f in staging.iterdir()]
    log(text)
    log(wrote_line(out_dir, written))
    return summary


def status(prog: str, summary: dict) -> int:
    """0, or (some runs stopped early) one line naming each and why, and EXIT_RUN_FAILED."""
    stopped = [f"{r['scenario']}: {r['stopped_early']}" for r in summary["rows"] if r["stopped_early"]]
    if not stopped:
        return 0
    print(f"{prog}: stopped early (outputs written up to then): {'; '.join(stopped)}", file=sys.stderr)
    return EXIT_RUN_FAILED


def main(argv=None, prog: str = "drill") -> int:
    """The `kernel-drake drill` command: parse `argv`, run, return the exit code."""
    parser = add_scenario_set_arguments(ArgumentParser(prog=prog, description=__doc__), kind="drill", out="out/drill")
    parser.add_argument("--record", default="kernel", help="the method whose run is recorded (default: kernel)")
    add_json_argument(parser, what="drill.json's content; the progress and the table go to stderr")
    add_cluster_arguments(parser)
    args = parser.parse_args(argv)
    check_cluster_arguments(parser, args)

    def body() -> int:
        summary = json_result(args.json, lambda: run(out_dir=args.out, paths=args.scenarios, overrides=args.set,
                              record=args.record, workers=args.workers, scheduler=args.scheduler))  # fmt: skip
        return status(prog, summary)

    return run_guarded(prog, body)


if __name__ == "__main__":
    sys.exit(main())
