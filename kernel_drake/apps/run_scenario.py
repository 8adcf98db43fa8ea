"""Run one scenario — a file, or the name of a shipped one (`kernel-drake run paper_frontal_push`) —
and write, all together, into --out: logs.npz and summary.json, with --graphviz diagram.dot,
with --plots the figure set of the paper's Figs. 7-10 for this run (figures/), with --record a
standalone 3-D recording (recording.html), all from the same simulation. --set PATH=VALUE
overrides a field without editing the file (e.g. --set pushes[0].peak_N=20 --set
kernel.anchor=projected); the overrides are named in the summary. Prints the headline numbers
(--json: the whole summary).

Bad input prints one line naming the file, the field and the reason, and exits 2 with nothing
written. A run that stops early (it blew up, left the joint ranges, ...) writes its outputs up to
that moment, says why in one line and exits 3; an output that cannot be written exits 4.
"""

import sys
from pathlib import Path

from kernel_drake import __version__
from kernel_drake.apps.cli import (
    ArgumentParser,
    add_json_argument,
    add_out_argument,
    add_set_argument,
    json_text,
    run_guarded,
    run_status,
)
from kernel_drake.apps.launch import lazy
from kernel_drake.data import scenario_file
from kernel_drake.outputs import OutputDirectory, markdown_table, write_file, write_json, write_npz
from kernel_drake.sim.scenario import load_scenario

builder = lazy("kernel_drake.sim.builder")
plots = lazy("kernel_drake.viz.plots")
recording = lazy("kernel_drake.viz.recording")


def run(*, scenario_path, out_dir, graphviz=False, plots_=False, record=False, overrides=()) -> dict:
    """Simulate the scenario once; write its outputs together into `out_dir`; returns the summary."""
    path = scenario_file(scenario_path)
    scenario = load_scenario(path, overrides=overrides)
    OutputDirectory(out_dir).check()  # a bad --out is said before the simulation
    diagram, handles = builder.build_diagram(scenario)
    result = builder.run_built(scenario, diagram, handles)
    summary = {**result.summary(), "scenario_file": str(path), "overrides": list(overrides),
               "kernel_drake_version": __version__}  # fmt: skip
    with OutputDirectory(out_dir) as staging:
        write_npz(staging / "logs.npz", result.arrays())
        write_json(staging / "summary.json", summary)
        if graphviz:
            dot = diagram.GetGraphvizString(max_depth=1)
            write_file(staging / "diagram.dot", lambda p: p.write_text(dot))
        if plots_:
            plots.figure_set(result, staging / "figures")
        if record:
            recording.write_recording(staging / "recording.html", result, scenario, recording.quiet_meshcat())
    return summary


def headline(summary: dict) -> str:
    """The numbers one looks at first, as a table."""
    m, t, d, k = summary["measured"], summary["theoretical"], summary["deviation"], summary["kernel"]
    stopped = summary["stats"].get("stopped_early")
    rows = [
        ("measured orientation error, max", f"{m['orientation_error_rad']['max']:.3e}", "rad"),
        ("theoretical orientation error, max", f"{t['orientation_error_rad']['max']:.3e}", "rad"),
        ("deviation (measured vs theoretical), max", f"{d['orientation_rad']['max']:.3e}", "rad"),
        ("measured position error, max norm", f"{m['position_error_mm']['max_norm']:.3f}", "mm"),
        ("anchors (kernel trajectories)", k["anchors"], ""),
        ("self-motion", k["status"], ""),
        ("peak push", f"{summary['push']['peak_N']:.1f}", "N"),
        ("torque saturated", "yes" if summary["torque_Nm"]["saturated"] else "no", ""),
        ("stopped early", stopped["reason"] if stopped else "no", ""),
    ]
    return markdown_table(("quantity", "value", "unit"), rows)


def main(argv=None, prog: str = "run_scenario") -> int:
    """The `kernel-drake run` command: parse `argv`, run, return the exit code."""
    parser = ArgumentParser(prog=prog, description=__doc__)
    parser.add_argument("scenario", help="scenario YAML file, or the name of a shipped scenario (see diagrams/)")
    add_out_argument(parser, None, shown="out/<scenario name>")
    add_set_argument(parser)
    parser.add_argument("--plots", action="store_true", help="also write the figures of this run (figures/)")
    parser.add_argument("--record", action="store_true", help="also write a 3-D recording (recording.html)")
    parser.add_argument("--graphviz", action="store_true", help="also write the diagram as diagram.dot")
    add_json_argument(parser, what="the whole summary, as in summary.json")
    args = parser.parse_args(argv)
    out = Path(args.out or Path("out") / Path(args.scenario).stem)

    def body() -> int:
        summary = run(scenario_path=args.scenario, out_dir=out, graphviz=args.graphviz, plots_=args.plots,
                      record=args.record, overrides=args.set)  # fmt: skip
        print(json_text(summary) if args.json else headline(summary))
        print(f"wrote {out}/ (logs.npz, summary.json" + ", figures/" * args.plots + ", recording.html" * args.record
              + ", diagram.dot" * args.graphviz + ")")  # fmt: skip
        return run_status(prog, args.scenario, summary)

    return run_guarded(prog, body)


if __name__ == "__main__":
    sys.exit(main())
