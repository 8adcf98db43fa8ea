"""Reproduce the paper's section 5: every experiment, its figures, its numbers beside ours, and a
3-D recording of each, into --out (default out/paper/).

Writes figures/fig*.png (the paper's Figs. 3-15), summary.md and summary.json (the paper's numbers,
ours, their ratio, calibrated or predicted, and why where they differ by more than 25 %),
recordings/<experiment>.html (standalone Meshcat recordings) and logs/<experiment>.npz.
"""

import argparse
import sys
import time
from pathlib import Path

from pydrake.geometry import Meshcat

from kernel_drake import paper, paper_figures
from kernel_drake.cli import run_guarded
from kernel_drake.diagram import build_diagram, run_built
from kernel_drake.recording import write_recording
from kernel_drake.results import write_atomically, write_json, write_npz
from kernel_drake.scenario import CALIBRATED_Q7_RATE_RAD_PER_S, as_dict, load_scenario


def run(*, out_dir, duration_s: float | None = None, record: bool = True, log=print) -> dict:
    """Run the five experiments and write everything; returns the summary (also in summary.json)."""
    start = time.perf_counter()
    out = Path(out_dir)
    meshcat = Meshcat() if record else None
    runs, summaries, files = {}, {}, {"recordings": [], "logs": []}
    for i, name in enumerate(paper.EXPERIMENTS, 1):
        path = paper.scenario_path(name)
        scenario = load_scenario(path)
        if duration_s is not None:
            scenario.duration_s = duration_s
        t0 = time.perf_counter()
        result = run_built(scenario, *build_diagram(scenario, source=str(path)))
        runs[name], summaries[name] = result, result.summary()
        summaries[name]["scenario_file"] = str(path.relative_to(paper.DIAGRAMS_DIR.parent))
        summaries[name]["scenario_settings"] = as_dict(scenario)
        files["logs"].append(str(write_npz(out / "logs" / f"{name}.npz", result)))
        message = f"[{i}/{len(paper.EXPERIMENTS)}] {name}: simulated {scenario.duration_s:g} s in {time.perf_counter() - t0:.2f} s"
        if record:
            t1 = time.perf_counter()
            files["recordings"].append(
                str(write_recording(out / "recordings" / f"{name}.html", result, scenario, meshcat))
            )
            message += f", recorded in {time.perf_counter() - t1:.2f} s"
        log(message)
    t0 = time.perf_counter()
    files["figures"] = [str(p) for p in paper_figures.write_figures(runs, out / "figures")]
    log(f"figures: {len(files['figures'])} PNG in {time.perf_counter() - t0:.2f} s")
    rows = paper.compare(summaries)
    summary = {
        "calibration": {
            "q7_rate_rad_per_s": CALIBRATED_Q7_RATE_RAD_PER_S,
            "target": "theoretical orientation error of paper_single_kernel at 3 s = 0.1846 rad",
        },
        "comparison": rows,
        "orderings": paper.ordering_checks(summaries),
        "experiments": summaries,
        "files": files,
        "wall_time_s": None,
    }
    summary["wall_time_s"] = time.perf_counter() - start
    markdown = paper.markdown_summary(rows, summaries)
    write_atomically(out / "summary.md", lambda p: p.write_text(markdown))
    write_json(out / "summary.json", summary)
    log("")
    log(paper.markdown_table(rows))
    log("")
    for check, holds in summary["orderings"].items():
        log(f"{'holds' if holds else 'FAILS'}: {check}")
    log(
        f"\nwrote {out}/summary.md, {out}/summary.json, {out}/figures/ ({len(files['figures'])} PNG), "
        f"{out}/recordings/ ({len(files['recordings'])} HTML), {out}/logs/ in {summary['wall_time_s']:.1f} s"
    )
    return summary


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", default="out/paper", help="output directory (default: out/paper)")
    parser.add_argument("--duration", type=float, help="override every experiment's duration (s), for quick checks")
    parser.add_argument("--no-record", action="store_true", help="skip the 3-D recordings")
    args = parser.parse_args(argv)
    if args.duration is not None and not args.duration > 0:
        print(f"reproduce_paper: --duration: must be positive, got {args.duration}", file=sys.stderr)
        return 2

    def body() -> int:
        run(out_dir=args.out, duration_s=args.duration, record=not args.no_record)
        return 0

    return run_guarded("reproduce_paper", body)


if __name__ == "__main__":
    sys.exit(main())
