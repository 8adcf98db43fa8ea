"""Record any scenario as a standalone 3-D HTML file (Drake's Meshcat, playable offline): the arm,
the push as an arrow scaled by its force, the tool point's measured and theoretical paths and
the reference pose, written to DIR/<scenario file name>.html (--out DIR, default out/recordings/;
only that file is replaced). Open the file in a browser; the animation controls are under "Open
Controls". A run that stops early is recorded up to then, and the exit code is 3.
"""

import stat
import sys
from pathlib import Path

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
from kernel_drake.config import InputError
from kernel_drake.data import scenario_file
from kernel_drake.outputs import OutputError
from kernel_drake.sim.scenario import load_scenario

builder = lazy("kernel_drake.sim.builder")
recording = lazy("kernel_drake.viz.recording")

DEFAULT_OUT = "out/recordings"


def recording_path(out_dir, scenario_path) -> Path:
    """DIR/<scenario file name>.html; `out_dir` must be a folder (absent: made), not an HTML file name."""
    out = Path(out_dir)
    if out.suffix.lower() in (".html", ".htm") and not out.is_dir():
        raise InputError(f"--out {str(out)[:80]}: a folder, not a file: the recording goes to "
                         f"DIR/{Path(scenario_path).stem}.html")  # fmt: skip
    if out.is_symlink() or (out.exists() and not stat.S_ISDIR(out.stat().st_mode)):
        raise OutputError(f"{out}: exists and is not a directory; give a folder for the recording")
    return out / f"{Path(scenario_path).stem}.html"


def run(*, scenario_path, out_dir=DEFAULT_OUT, overrides=()) -> dict:
    """Simulate the scenario and write its recording into `out_dir`; returns the run's summary."""
    scenario_path = scenario_file(scenario_path)
    scenario = load_scenario(scenario_path, overrides=overrides)
    target = recording_path(out_dir, scenario_path)  # a bad --out is said before the simulation
    result = builder.run_built(scenario, *builder.build_diagram(scenario))
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise OutputError(f"{target.parent}: cannot write here: {error.strerror}") from None
    path = recording.write_recording(target, result, scenario, recording.quiet_meshcat())
    print(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB, {result.t_s[-1]:.2f} s recorded)")
    return result.summary()


def main(argv=None, prog: str = "record") -> int:
    """The `kernel-drake record` command: parse `argv`, run, return the exit code."""
    parser = ArgumentParser(prog=prog, description=__doc__)
    parser.add_argument("scenario", help="scenario YAML file, or the name of a shipped scenario (see diagrams/)")
    add_out_argument(parser, DEFAULT_OUT, shown=f"{DEFAULT_OUT}; the recording is DIR/<scenario file name>.html")
    add_set_argument(parser)
    add_json_argument(parser, what="the run's summary")
    args = parser.parse_args(argv)

    def body() -> int:
        summary = run(scenario_path=args.scenario, out_dir=args.out, overrides=args.set)
        if args.json:
            print(json_text(summary))
        return run_status(prog, args.scenario, summary)

    return run_guarded(prog, body)


if __name__ == "__main__":
    sys.exit(main())
