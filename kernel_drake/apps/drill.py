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
"""

import itertools
import sys
import time
from pathlib import Path

from kernel_drake.apps.cli import ArgumentParser, run_guarded
from kernel_drake.data import DIAGRAMS_DIR, scenario_file
from kernel_drake.experiments.drilling import drill_metrics, drill_profile, feed_drift, method_and_hardware
from kernel_drake.outputs import OutputDirectory, write_json
from kernel_drake.robot.arm import load_arm
from kernel_drake.sim.builder import simulate
from kernel_drake.sim.scenario import load_scenario
from kernel_drake.viz.drilling import plot_breakthrough, plot_deviation, plot_drift, plot_forces, write_drill_recording

DRIFT_PERIODS_S = (0.1, 0.05, 0.01)
# The drift runs: (label, kernel rates replacing the scenario's; None: the scenario's own).
DRIFT_CASES = (("feed alone (ω = 0)", [0.0]), ("feed + kernel self-motion", None))
GOALS = {"max_lateral_mm": 0.5, "max_tilt_mrad": 5.0, "plunge_mm": 2.0}
BASE = ("kernel", "ideal")  # the row whose scenario gives the layer table, the shading and the drift runs


def scenario_files() -> list[Path]:
    """The shipped drilling scenarios, diagrams/drill_*.yaml."""
    return sorted(DIAGRAMS_DIR.glob("drill_*.yaml"))


def _simulate_all(paths, overrides) -> list[dict]:
    results = []
    for path in paths:
        scenario = load_scenario(path, overrides=overrides)
        method, hardware = method_and_hardware(scenario)
        start = time.perf_counter()
        run = simulate(scenario)
        wall = time.perf_counter() - start
        profile = drill_profile(run, scenario)
        metrics = drill_metrics(profile, scenario)
        stopped = run.stats.get("stopped_early")
        print(f"{method} ({hardware}): {wall:.1f} s wall, lateral {metrics['max_lateral_mm']:.3f} mm, "
              f"tilt {metrics['max_tilt_mrad']:.3f} mrad, plunge {metrics['plunge_mm']} mm", flush=True)  # fmt: skip
        results.append({"method": method, "hardware": hardware, "scenario": scenario, "run": run, "path": path,
                        "profile": profile, "metrics": metrics, "wall_s": wall,
                        "stopped_early": stopped["reason"] if stopped else None})  # fmt: skip
    return results


def _best(rows, hardware="ideal") -> dict | None:
    """The row on `hardware` with the smallest lateral deviation (then tilt)."""
    group = [r for r in rows if r["hardware"] == hardware]
    return min(group, key=lambda r: (r["max_lateral_mm"], r["max_tilt_mrad"])) if group else None


def _by_hardware(items) -> dict:
    """{hardware: its items}, ideal first, then the others in the order they come."""
    hardware = sorted(dict.fromkeys(i["hardware"] for i in items), key=lambda h: h != "ideal")
    return {h: [i for i in items if i["hardware"] == h] for h in hardware}


def _number(value, digits=3) -> str:
    return "–" if value is None else f"{value:.{digits}f}"


def _table(rows, base, drift) -> str:
    lines = ["# Drilling through cortical – cancellous – cortical bone (kernel_drake.apps.drill)", "",
             "| method | hardware | max lateral (mm) | max tilt (mrad) | max thrust (N) | max torque (N·mm) | "
             "max lag (mm) | breakthrough (s) | plunge (mm) | jump (mm) | overshoot (mm) | wall (s) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]  # fmt: skip
    for r in rows:
        lines.append(f"| {r['method']} | {r['hardware']} | {_number(r['max_lateral_mm'])} | "
                     f"{_number(r['max_tilt_mrad'])} | {_number(r['max_thrust_N'], 1)} | "
                     f"{_number(r['max_torque_Nmm'], 1)} | {_number(r['max_lag_mm'])} | "
                     f"{_number(r['breakthrough_s'], 2)} | {_number(r['plunge_mm'])} | {_number(r['jump_mm'])} | "
                     f"{_number(r['overshoot_mm'])} | {r['wall_s']:.1f} |")  # fmt: skip
    lines += ["", "Thrust per layer (front in the middle half of the layer) against the law at the commanded feed "
              f"({base['method']}, {base['hardware']} hardware):", "", "| layer | material | thrust (N) | law (N) |",
              "|---|---|---|---|"]  # fmt: skip
    lines += [
        f"| {x['layer']} | {x['material']} | {x['thrust_N']:.2f} | {x['law_thrust_N']:.2f} |" for x in base["layers"]
    ]
    lines += ["", "The feed's orientation drift (max theoretical orientation error, planned anchors) against T:", "",
              "| case | " + " | ".join(f"T = {T:g} s" for T in DRIFT_PERIODS_S) + " |",
              "|---|" + "---|" * len(DRIFT_PERIODS_S)]  # fmt: skip
    for label, cases in drift.items():
        lines.append(f"| {label} | " + " | ".join(f"{1e3 * c['max_orientation_rad']:.4g} mrad" for c in cases) + " |")
    return "\n".join(lines) + "\n"


def _goals(rows, drift) -> list[str]:
    lines = ["", "## Goals", ""]
    for hardware, group in _by_hardware(rows).items():
        best = _best(group, hardware)
        for key, limit in GOALS.items():
            met = [r["method"] for r in group if r[key] is not None and r[key] <= limit]
            missed = [r["method"] for r in group if r[key] is None or r[key] > limit]
            verdict = "met" if best[key] is not None and best[key] <= limit else "NOT met"
            lines.append(f"* {key} ≤ {limit:g} for the best ({hardware} hardware: {best['method']}, "
                         f"{_number(best[key])}): {verdict}; met by {', '.join(met) or 'none'}; "
                         f"not by {', '.join(missed) or 'none'}")  # fmt: skip
    for label, cases in drift.items():
        falling = all(b["max_orientation_rad"] < a["max_orientation_rad"] for a, b in itertools.pairwise(cases))
        lines.append(f"* drift falls as T falls ({label}): {'yes' if falling else 'NO'}")
    return lines


def _plots(results, base, staging) -> None:
    """The figures per hardware: drill_<figure>.png (ideal), drill_<figure>_<hardware>.png (the others)."""
    for hardware, group in _by_hardware(results).items():
        suffix = "" if hardware == "ideal" else f"_{hardware}"
        plot_forces(group, base, staging / f"drill_forces{suffix}.png", hardware=hardware)
        plot_deviation(group, base, staging / f"drill_deviation{suffix}.png", hardware=hardware)
        plot_breakthrough(group, staging / f"drill_breakthrough{suffix}.png", hardware=hardware)


def run(*, out_dir="out/drill", paths=None, overrides=(), record="kernel") -> dict:
    """Simulate the drilling scenarios and write the outputs; returns drill.json's content."""
    paths = [scenario_file(p) for p in paths] if paths else scenario_files()
    results = [r for group in _by_hardware(_simulate_all(paths, list(overrides))).values() for r in group]
    rows = [{"method": r["method"], "hardware": r["hardware"], "scenario": str(r["path"]), "wall_s": r["wall_s"],
             "stopped_early": r["stopped_early"], **r["metrics"]} for r in results]  # fmt: skip
    first = next((i for i, r in enumerate(rows) if (r["method"], r["hardware"]) == BASE), 0)  # layers, drift
    base = results[first]["scenario"]
    drift = {label: feed_drift(base, DRIFT_PERIODS_S, rate_rad_per_s=rates) for label, rates in DRIFT_CASES}
    summary = {"rows": rows, "drift": drift, "drift_scenario": str(results[first]["path"])}
    text = _table(rows, rows[first], drift) + "\n".join(_goals(rows, drift)) + "\n"
    with OutputDirectory(out_dir) as staging:
        write_json(staging / "drill.json", summary)
        (staging / "drill.md").write_text(text)
        _plots(results, base, staging)
        plot_drift(drift, staging / "drill_drift.png")
        for r in results:
            if r["method"] == record and r["hardware"] == "ideal":
                arm = load_arm(**r["scenario"].arm.model_arguments())
                write_drill_recording(staging / f"drill_{record}.html", r["run"], r["scenario"], arm=arm)
    print(text)
    return summary


def main(argv=None, prog: str = "drill") -> int:
    """The `kernel-drake drill` command: parse `argv`, run, return the exit code."""
    parser = ArgumentParser(prog=prog, description=__doc__)
    parser.add_argument("--out", default="out/drill", help="output directory (default: out/drill)")
    parser.add_argument(
        "--scenarios", nargs="+", help="drilling scenario files or shipped names (default: diagrams/drill_*.yaml)"
    )
    parser.add_argument("--set", action="append", default=[], metavar="PATH=VALUE", help="override in every scenario")
    parser.add_argument("--record", default="kernel", help="the method whose run is recorded (default: kernel)")
    args = parser.parse_args(argv)
    return run_guarded(prog, lambda: run(out_dir=args.out, paths=args.scenarios, overrides=args.set,
                                         record=args.record) and 0)  # fmt: skip


if __name__ == "__main__":
    sys.exit(main())
