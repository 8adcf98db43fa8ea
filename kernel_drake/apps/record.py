"""Record any scenario as a standalone 3-D HTML file (Drake's Meshcat, playable offline): the arm,
the push as an arrow scaled by its force, the tool point's measured and theoretical paths and
the reference pose. Open the file in a browser; the animation controls are under "Open Controls".
A run that stops early is recorded up to then, and the exit code is 3.
"""

import sys
from pathlib import Path

from kernel_drake.apps.cli import ArgumentParser, run_guarded, run_status
from kernel_drake.apps.launch import lazy
from kernel_drake.data import scenario_file
from kernel_drake.sim.scenario import load_scenario

builder = lazy("kernel_drake.sim.builder")
recording = lazy("kernel_drake.viz.recording")


def run(*, scenario_path, out_path) -> dict:
    """Simulate the scenario and write its recording; returns the run's summary."""
    scenario_path = scenario_file(scenario_path)
    scenario = load_scenario(scenario_path)
    result = builder.run_built(scenario, *builder.build_diagram(scenario))
    path = recording.write_recording(out_path, result, scenario, recording.quiet_meshcat())
    print(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB, {result.t_s[-1]:.2f} s recorded)")
    return result.summary()


def main(argv=None, prog: str = "record") -> int:
    """The `kernel-drake record` command: parse `argv`, run, return the exit code."""
    parser = ArgumentParser(prog=prog, description=__doc__)
    parser.add_argument("scenario", help="scenario YAML file, or the name of a shipped scenario (see diagrams/)")
    parser.add_argument("--out", help="HTML file to write (default: out/<scenario file name>.html)")
    args = parser.parse_args(argv)
    out = Path(args.out or Path("out") / f"{Path(args.scenario).stem}.html")

    def body() -> int:
        return run_status(prog, args.scenario, run(scenario_path=args.scenario, out_path=out))

    return run_guarded(prog, body)


if __name__ == "__main__":
    sys.exit(main())
