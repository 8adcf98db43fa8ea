"""Reproduce the paper's section 5: every experiment, its figures, its numbers beside ours, and a
3-D recording of each, into --out (default out/paper/).

Writes figures/fig*.png (the paper's Figs. 3-15), summary.md and summary.json (the paper's numbers,
ours, their ratio, calibrated or predicted, and why where they differ by more than 25 %),
recordings/<experiment>.html (standalone Meshcat recordings) and logs/<experiment>.npz.

The experiments run as study points: on a LocalCluster of --workers processes (default one per
core), or on the running cluster at --scheduler.
"""

import sys
import time
from pathlib import Path

from kernel_drake import __version__
from kernel_drake.apps.cli import (
    ArgumentParser,
    add_cluster_arguments,
    add_json_argument,
    add_out_argument,
    add_set_argument,
    check_cluster_arguments,
    json_result,
    positive_seconds,
    run_guarded,
)
from kernel_drake.apps.launch import lazy
from kernel_drake.outputs import OutputDirectory, write_file, write_json, write_npz
from kernel_drake.sim.scenario import CALIBRATED_Q7_RATE_RAD_PER_S, as_dict, load_scenario

hardware_prediction = lazy("kernel_drake.experiments.hardware_prediction")
paper = lazy("kernel_drake.experiments.paper")
paper_figures = lazy("kernel_drake.experiments.paper_figures")
recording = lazy("kernel_drake.viz.recording")
scenario_set = lazy("kernel_drake.studies.scenario_set")


def load_experiments(*, duration_s: float | None = None, overrides=()) -> list[tuple]:
    """(path, scenario, overrides) of the five experiments, with `overrides` (PATH=VALUE) and, given, the
    duration; a bad one is an error before anything runs."""
    mine = [*overrides, *([f"duration_s={duration_s!r}"] if duration_s is not None else [])]
    return [(path, load_scenario(path, overrides=mine), mine) for path in map(paper.scenario_path, paper.EXPERIMENTS)]


def simulate_experiments(loaded, *, workers=None, scheduler=None, log=print) -> tuple[dict, dict, dict]:
    """Simulate the experiments `loaded` (`load_experiments`) as study points (a LocalCluster of
    `workers`, or the scheduler at `scheduler`); returns their runs, summaries and scenarios by name."""
    runs, summaries, scenarios = {}, {}, {}
    points = scenario_set.run_scenarios(loaded, paper.PAPER, workers=workers, scheduler=scheduler,
                                        label="reproduce", log=log)  # fmt: skip
    for (path, scenario, _), point in zip(loaded, points):
        name = scenario.name
        runs[name], summaries[name], scenarios[name] = point["arrays"]["run"], point["record"]["summary"], scenario
        summaries[name]["scenario_file"] = str(path.relative_to(paper.DIAGRAMS_DIR.parent))
        summaries[name]["scenario_settings"] = as_dict(scenario)
        log(f"{name}: simulated {scenario.duration_s:g} s in {point['timing']['wall_s']:.2f} s")
    return runs, summaries, scenarios


def write_outputs(staging: Path, runs: dict, scenarios: dict, *, record: bool, log=print) -> dict:
    """Logs, recordings and figures into `staging`; the written files, relative to it, by kind."""
    files = {"logs": [], "recordings": []}
    meshcat = recording.quiet_meshcat() if record else None
    for name, result in runs.items():
        files["logs"].append(str(write_npz(staging / "logs" / f"{name}.npz", result.arrays()).relative_to(staging)))
        if record:
            t0 = time.perf_counter()
            path = recording.write_recording(staging / "recordings" / f"{name}.html", result, scenarios[name], meshcat)
            files["recordings"].append(str(path.relative_to(staging)))
            log(f"{name}: recorded in {time.perf_counter() - t0:.2f} s")
    t0 = time.perf_counter()
    figures = paper_figures.write_figures(runs, staging / "figures")
    files["figures"] = [str(p.relative_to(staging)) for p in figures]
    log(f"figures: {len(figures)} PNG in {time.perf_counter() - t0:.2f} s")
    return files


def run(*, out_dir, duration_s: float | None = None, record: bool = True, overrides=(), workers=None, scheduler=None,
        log=print) -> dict:  # fmt: skip
    """Run the five experiments (on the study engine: a LocalCluster of `workers`, or the scheduler at
    `scheduler`) and write everything, all together, into `out_dir`; returns the summary (also in summary.json)."""
    start = time.perf_counter()
    out = Path(out_dir)
    loaded = load_experiments(duration_s=duration_s, overrides=overrides)
    OutputDirectory(out).check()  # a bad --out or --set is said before the simulations
    runs, summaries, scenarios = simulate_experiments(loaded, workers=workers, scheduler=scheduler, log=log)
    prediction = hardware_prediction.load_cache()  # None: no realistic-hardware column
    rows = hardware_prediction.attach(paper.compare(summaries), prediction)
    summary = {
        "kernel_drake_version": __version__,
        "calibration": {
            "q7_rate_rad_per_s": CALIBRATED_Q7_RATE_RAD_PER_S,
            "target": "theoretical orientation error of paper_single_kernel at 3 s = 0.1846 rad",
        },
        "comparison": rows,
        "orderings": paper.ordering_checks(summaries),
        "experiments": summaries,
    }
    with OutputDirectory(out) as staging:
        summary["files"] = write_outputs(staging, runs, scenarios, record=record, log=log)
        summary["wall_time_s"] = time.perf_counter() - start
        markdown = paper.markdown_summary(rows, summaries, extra=hardware_prediction.markdown(rows, prediction))
        write_file(staging / "summary.md", lambda p: p.write_text(markdown))
        write_json(staging / "summary.json", summary)
    log("")
    log(paper.markdown_table(rows))
    log("")
    for check, holds in summary["orderings"].items():
        log(f"{'holds' if holds else 'FAILS'}: {check}")
    files = summary["files"]
    log(
        f"\nwrote {out}/summary.md, {out}/summary.json, {out}/figures/ ({len(files['figures'])} PNG), "
        f"{out}/recordings/ ({len(files['recordings'])} HTML), {out}/logs/ in {summary['wall_time_s']:.1f} s"
    )
    return summary


def main(argv=None, prog: str = "reproduce_paper") -> int:
    """The `kernel-drake reproduce` command: parse `argv`, run, return the exit code."""
    parser = ArgumentParser(prog=prog, description=__doc__)
    add_out_argument(parser, "out/paper")
    parser.add_argument(
        "--duration", type=positive_seconds, help="override every experiment's duration (s), for quick checks"
    )
    parser.add_argument("--no-record", action="store_true", help="skip the 3-D recordings")
    add_set_argument(parser, scope="in every experiment (the comparison is then with the changed scenarios)")
    add_json_argument(parser, what="the summary, as in summary.json; the progress goes to stderr")
    add_cluster_arguments(parser)
    args = parser.parse_args(argv)
    check_cluster_arguments(parser, args)

    def body() -> int:
        json_result(args.json, lambda: run(out_dir=args.out, duration_s=args.duration, record=not args.no_record,
                                           overrides=args.set, workers=args.workers, scheduler=args.scheduler))  # fmt: skip
        return 0

    return run_guarded(prog, body)


if __name__ == "__main__":
    sys.exit(main())
