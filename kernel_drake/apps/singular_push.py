"""Run a scenario that heads for a singular configuration (default diagrams/singular_push.yaml)
and plot what happens: the Jacobian's smallest singular value and the kernel dimension at each
anchor, the joints, the desired joint rates against their limits, torque saturation, the
push and the orientation error. Writes singular_push.png and summary.json into --out.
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
from kernel_drake.data import DIAGRAMS_DIR, scenario_file
from kernel_drake.outputs import OutputDirectory, write_json
from kernel_drake.sim.scenario import load_scenario

builder = lazy("kernel_drake.sim.builder")
method_plots = lazy("kernel_drake.viz.method_plots")

DEFAULT = DIAGRAMS_DIR / "singular_push.yaml"


def main(argv=None, prog: str = "singular_push") -> int:
    """The `kernel-drake singular` command: parse `argv`, run, return the exit code."""
    parser = ArgumentParser(prog=prog, description=__doc__)
    parser.add_argument(
        "scenario", nargs="?", default=str(DEFAULT), help="scenario YAML file or shipped name (default: %(default)s)"
    )
    add_out_argument(parser, "out/singular_push")
    add_set_argument(parser)
    add_json_argument(parser, what="the run's summary, as in summary.json")
    args = parser.parse_args(argv)
    return run_guarded(prog, lambda: report(args, prog))


def report(args, prog: str = "singular_push") -> int:
    """Simulate the scenario, plot it, write its summary and say what happened."""
    path = scenario_file(args.scenario)
    scenario = load_scenario(path, overrides=getattr(args, "set", ()))
    OutputDirectory(args.out).check()
    diagram, handles = builder.build_diagram(scenario)
    result = builder.run_built(scenario, diagram, handles)
    summary = {**result.summary(), "kernel_drake_version": __version__}
    k = summary["kernel"]
    out = Path(args.out)
    with OutputDirectory(out) as staging:
        _write(staging, result, scenario, handles, summary)
    held = k["held_from_s"]
    if getattr(args, "json", False):
        print(json_text(summary))
    print(
        f"{scenario.name}: {k['status']}"
        + (f" from t = {held:.3f} s" if held is not None else "")
        + f"; smallest σ_min {k['min_singular_value']:.4f}, kernel dimensions {k['kernel_dimensions']}, "
        f"torque saturated: {summary['torque_Nm']['saturated']}; wrote {out}/singular_push.png"
    )
    return run_status(prog, args.scenario, summary)


def _write(staging, result, scenario, handles, summary) -> None:
    k = summary["kernel"]
    method_plots.singular_push(
        staging / "singular_push.png",
        result,
        name=scenario.name,
        kernel=k,
        min_singular_value=scenario.kernel.min_singular_value,
        v_limit_rad_per_s=handles.arm.v_limit_rad_per_s,
    )
    write_json(staging / "summary.json", summary)


if __name__ == "__main__":
    sys.exit(main())
