"""How re-anchoring bounds the drift of a kernel trajectory: the same scenario with kernel.period_s
swept (0 = one trajectory from the start). A kernel trajectory is straight in joint space, so the
tool's theoretical orientation (q_d through the model) drifts off the reference as the arm moves
away from the anchor; every anchor recomputes the kernel direction (A and L) and restarts that
drift. Prints the largest
theoretical orientation error per period, writes drift.json and plots drift.png."""

import argparse
import dataclasses
from pathlib import Path

from matplotlib.figure import Figure

from kernel_drake.data import scenario_file
from kernel_drake.outputs import markdown_table, write_json
from kernel_drake.sim.builder import simulate
from kernel_drake.sim.scenario import load_scenario

PERIODS_S = (0.0, 1.0, 0.5, 0.25, 0.1)


def run(*, scenario, periods_s=PERIODS_S, out: Path) -> dict:
    """Simulate `scenario` once per kernel period; returns {period_s: max drift (rad)}."""
    fig = Figure(figsize=(8, 4.5), layout="constrained")
    ax = fig.subplots()
    drift_rad = {}
    for period_s in periods_s:
        kernel = dataclasses.replace(scenario.kernel, period_s=period_s)
        result = simulate(dataclasses.replace(scenario, kernel=kernel))  # validated again by the builder
        error_rad = result.orientation_error_rad["theoretical"]
        drift_rad[period_s] = float(error_rad.max())
        ax.plot(result.t_s, error_rad, label=f"period {period_s:g} s" if period_s else "one trajectory")
    ax.set(xlabel="t (s)", ylabel="theoretical orientation error (rad)", yscale="log", ylim=(1e-5, None))
    ax.set_title(f"{scenario.name}: re-anchoring every kernel.period_s")
    ax.legend(fontsize=8)
    out.mkdir(parents=True, exist_ok=True)
    fig.savefig(out / "drift.png", dpi=100)
    write_json(out / "drift.json", {"periods_s": list(drift_rad), "max_drift_rad": list(drift_rad.values())})
    rows = [(f"{p:g}" if p else "0 (one trajectory)", f"{d:.3e}") for p, d in drift_rad.items()]
    print(markdown_table(("kernel.period_s", "max theoretical orientation error (rad)"), rows))
    print(f"wrote {out / 'drift.png'} and {out / 'drift.json'}")
    return drift_rad


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("scenario", nargs="?", default="paper_frontal_push", help="a shipped name or a YAML file")
    parser.add_argument("--periods", type=float, nargs="+", default=PERIODS_S, help="kernel.period_s values, s")
    parser.add_argument(
        "--set", action="append", default=[], metavar="PATH=VALUE", help="override a field: duration_s=1"
    )
    parser.add_argument("--out", type=Path, default=Path("out/examples/drift"), help="output folder")
    args = parser.parse_args()
    scenario = load_scenario(scenario_file(args.scenario), overrides=args.set)
    run(scenario=scenario, periods_s=args.periods, out=args.out)


if __name__ == "__main__":
    main()
