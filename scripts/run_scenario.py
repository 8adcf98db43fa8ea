"""Run one scenario file: write its logs (logs.npz) and summary.json into --out, print the summary.

Bad input (a malformed file, an unknown field or push, a non-positive gain or period, a start
the arm cannot take) prints one line naming the file, the field and the reason, and exits 2
with nothing written. A run that blows up (a non-finite or exploding state) or fails inside
Drake stops there: its logs and summary up to that moment are written, one line says why,
and the exit code is 3.
"""

import argparse
import json
import sys
from pathlib import Path

from kernel_drake.cli import EXIT_RUN_FAILED, run_guarded
from kernel_drake.diagram import build_diagram, run_built
from kernel_drake.results import write_atomically, write_json, write_npz
from kernel_drake.scenario import load_scenario


def run(*, scenario_path, out_dir, graphviz: bool = False) -> dict:
    """Simulate the scenario at `scenario_path`; write logs.npz, summary.json (and diagram.dot)."""
    scenario = load_scenario(scenario_path)
    diagram, handles = build_diagram(scenario, source=str(scenario_path))
    run_ = run_built(scenario, diagram, handles)
    summary = run_.summary()
    out_dir = Path(out_dir)
    write_npz(out_dir / "logs.npz", run_)
    write_json(out_dir / "summary.json", summary)
    if graphviz:
        dot = diagram.GetGraphvizString(max_depth=1)
        write_atomically(out_dir / "diagram.dot", lambda p: p.write_text(dot))
    return summary


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("scenario", help="scenario YAML file (see diagrams/)")
    parser.add_argument("--out", help="output directory (default: out/<scenario file name>)")
    parser.add_argument("--graphviz", action="store_true", help="also write the diagram as diagram.dot")
    args = parser.parse_args(argv)
    out = Path(args.out or Path("out") / Path(args.scenario).stem)

    def body() -> int:
        summary = run(scenario_path=args.scenario, out_dir=out, graphviz=args.graphviz)
        print(json.dumps(summary, indent=2))
        written = ["logs.npz", "summary.json"] + (["diagram.dot"] if args.graphviz else [])
        print("wrote " + ", ".join(str(out / name) for name in written))
        stopped = summary["stats"].get("stopped_early")
        if stopped:
            print(f"run_scenario: {args.scenario}: {stopped['reason']} (logs kept up to then)", file=sys.stderr)
            return EXIT_RUN_FAILED
        return 0

    return run_guarded("run_scenario", body)


if __name__ == "__main__":
    sys.exit(main())
