"""Simulate a shipped scenario (by default the paper's frontal push), print the largest
orientation deviation of the tool, and plot the joints' motion q - q0 and the tool's orientation
error (measured and theoretical) into a PNG."""

import argparse
from pathlib import Path

from matplotlib.figure import Figure

from kernel_drake.data import scenario_file
from kernel_drake.sim.builder import build_diagram, run_built
from kernel_drake.sim.scenario import load_scenario


def run(*, scenario, out: Path) -> Path:
    """Build and simulate `scenario`; write out/<name>.png; returns the PNG's path."""
    diagram, handles = build_diagram(scenario)
    result = run_built(scenario, diagram, handles)
    deviation_rad, _ = result.deviation()
    print(f"{scenario.name}: {result.t_s[-1]:.2f} s simulated, {len(result.anchor_times)} anchors")
    print(f"max orientation deviation (measured vs theoretical): {deviation_rad.max():.3e} rad")

    fig = Figure(figsize=(8, 6), layout="constrained")
    joints, orientation = fig.subplots(2, 1, sharex=True)
    for j, name in enumerate(result.joint_names):
        joints.plot(result.t_s, result.q_rad[:, j] - handles.q0[j], label=name)
    joints.set_ylabel("q - q0 (rad)")
    joints.legend(fontsize=7, ncol=4)
    for kind, error_rad in result.orientation_error_rad.items():
        orientation.plot(result.t_s, error_rad, label=kind)
    orientation.set(xlabel="t (s)", ylabel="orientation error (rad)")
    orientation.legend(fontsize=8)
    fig.suptitle(scenario.description or scenario.name)
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{scenario.name}.png"
    fig.savefig(path, dpi=100)
    print(f"wrote {path}")
    return path


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("scenario", nargs="?", default="paper_frontal_push", help="a shipped name or a YAML file")
    parser.add_argument("--duration", type=float, help="simulated time, s (default: the scenario's)")
    parser.add_argument("--out", type=Path, default=Path("out/examples"), help="output folder")
    args = parser.parse_args()
    overrides = [f"duration_s={args.duration}"] if args.duration else []
    scenario = load_scenario(scenario_file(args.scenario), overrides=overrides)
    run(scenario=scenario, out=args.out)


if __name__ == "__main__":
    main()
