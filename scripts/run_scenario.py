"""Run one scenario file: write its logs (logs.npz) and summary.json into --out, print the summary.

Bad input (a malformed file, an unknown field or push, a non-positive gain or period, a start
the arm cannot take) prints one line naming the file, the field and the reason, and exits 2
with nothing written. A run that blows up (a non-finite or exploding state) or fails inside
Drake stops there: its logs and summary up to that moment are written, one line says why,
and the exit code is 3.
"""

import json
import sys
from pathlib import Path

from kernel_drake.cli import ArgumentParser, run_guarded, run_status
from kernel_drake.diagram import build_diagram, run_built
from kernel_drake.outputs import OutputDirectory, write_file, write_json
from kernel_drake.results import write_npz
from kernel_drake.scenario import load_scenario

OUTPUTS = ("logs.npz", "summary.json")


def run(*, scenario_path, out_dir, graphviz: bool = False) -> dict:
    """Simulate the scenario at `scenario_path`; write logs.npz, summary.json (and diagram.dot),
    all together, into `out_dir`."""
    scenario = load_scenario(scenario_path)
    diagram, handles = build_diagram(scenario, source=str(scenario_path))
    run_ = run_built(scenario, diagram, handles)
    summary = run_.summary()
    with OutputDirectory(out_dir) as staging:
        write_npz(staging / "logs.npz", run_)
        write_json(staging / "summary.json", summary)
        if graphviz:
            dot = diagram.GetGraphvizString(max_depth=1)
            write_file(staging / "diagram.dot", lambda p: p.write_text(dot))
    return summary


def main(argv=None) -> int:
    parser = ArgumentParser(prog="run_scenario", description=__doc__)
    parser.add_argument("scenario", help="scenario YAML file (see diagrams/)")
    parser.add_argument("--out", help="output directory (default: out/<scenario file name>)")
    parser.add_argument("--graphviz", action="store_true", help="also write the diagram as diagram.dot")
    args = parser.parse_args(argv)
    out = Path(args.out or Path("out") / Path(args.scenario).stem)

    def body() -> int:
        summary = run(scenario_path=args.scenario, out_dir=out, graphviz=args.graphviz)
        print(json.dumps(summary, indent=2))
        written = [*OUTPUTS, *(["diagram.dot"] if args.graphviz else [])]
        print("wrote " + ", ".join(str(out / name) for name in written))
        return run_status("run_scenario", args.scenario, summary)

    return run_guarded("run_scenario", body)


if __name__ == "__main__":
    sys.exit(main())
