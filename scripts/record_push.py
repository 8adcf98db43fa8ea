"""Simulate a push and write a standalone 3-D recording (Drake's Meshcat, one HTML file that
plays offline): the arm, the push as an arrow, the measured and theoretical tool paths magnified
and the reference pose. Open <name>.html in a browser; the animation controls are under
"Open Controls"."""

import argparse
from pathlib import Path

from kernel_drake.data import scenario_file
from kernel_drake.sim.builder import simulate
from kernel_drake.sim.scenario import load_scenario
from kernel_drake.viz.recording import quiet_meshcat, write_recording


def run(*, scenario, out: Path, path_scale: float = 100.0) -> Path:
    """Simulate `scenario`, replay its logs in Meshcat and write out/<name>.html; returns its path."""
    result = simulate(scenario)
    meshcat = quiet_meshcat()  # Drake's Meshcat server, without its "listening at" line
    path = write_recording(out / f"{scenario.name}.html", result, scenario, meshcat, path_scale=path_scale)
    print(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB, {result.t_s[-1]:.2f} s recorded)")
    return path


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("scenario", nargs="?", default="paper_push_left", help="a shipped name or a YAML file")
    parser.add_argument("--duration", type=float, help="simulated time, s (default: the scenario's)")
    parser.add_argument("--path-scale", type=float, default=100.0, help="magnification of the tool paths")
    parser.add_argument("--out", type=Path, default=Path("out/examples"), help="output folder")
    args = parser.parse_args()
    overrides = [f"duration_s={args.duration}"] if args.duration else []
    scenario = load_scenario(scenario_file(args.scenario), overrides=overrides)
    run(scenario=scenario, out=args.out, path_scale=args.path_scale)


if __name__ == "__main__":
    main()
