"""Holding still, the paper's linear law (both senses) and the force-aware kernel law under a push
ramped to 1.5 × the start posture's static limit (default: diagrams/force_aware_push.yaml and
diagrams/force_aware_push_arm8.yaml; --set PATH=VALUE changes every scenario, e.g.
--set pushes[0].peak_N=145.1 ramps the 7-joint one to 1.75 ×). Writes comparison.md, comparison.json and
force_aware_push.png into --out: per scenario and method, the start's static limit, the push held
(criterion: 5 mrad, 2 mm from the reference pose, no saturation > 10 ms), the max deviations, the
longest saturation, the final torque margin and the final posture's static limit.
"""

import sys
from pathlib import Path

from kernel_drake.apps.cli import (
    ArgumentParser,
    add_json_argument,
    add_out_argument,
    add_set_argument,
    json_text,
    run_guarded,
)
from kernel_drake.apps.launch import lazy
from kernel_drake.data import DIAGRAMS_DIR, scenario_file
from kernel_drake.outputs import OutputDirectory, write_file, write_json
from kernel_drake.sim.scenario import load_scenario

compare = lazy("kernel_drake.experiments.force_aware_compare")
builder = lazy("kernel_drake.sim.builder")

DEFAULTS = [str(DIAGRAMS_DIR / "force_aware_push.yaml"), str(DIAGRAMS_DIR / "force_aware_push_arm8.yaml")]


def main(argv=None, prog: str = "force_aware_push") -> int:
    """The `kernel-drake force-aware` command: parse `argv`, run, return the exit code."""
    parser = ArgumentParser(prog=prog, description=__doc__)
    parser.add_argument("scenarios", nargs="*", default=DEFAULTS, help="force-aware scenario YAMLs (default: both)")
    add_out_argument(parser, "out/force_aware_push")
    add_set_argument(parser, scope="of every scenario, before the methods' own kernel overrides")
    add_json_argument(parser, what="the rows of comparison.json")
    args = parser.parse_args(argv)
    return run_guarded(prog, lambda: run(scenarios=args.scenarios, out=Path(args.out), overrides=args.set,
                                         json_=args.json))  # fmt: skip


def run(*, scenarios, out: Path, overrides=(), json_: bool = False) -> int:
    """Simulate every scenario (with `overrides`) with every method, write the comparison, print its table."""
    results, series = {}, {}
    for path in scenarios:  # a bad file, field or --out: said before the simulation modules load
        load_scenario(scenario_file(path), overrides=list(overrides))
    OutputDirectory(out).check()
    for path in scenarios:
        for method in compare.METHODS:
            scenario = compare.load_method(path, method, overrides)
            diagram, handles = builder.build_diagram(scenario)
            result = builder.run_built(scenario, diagram, handles)
            results[(scenario.name, method)] = compare.evaluate(scenario, result, handles.arm)
            series.setdefault(scenario.name, {})[method] = compare.run_series(scenario, result, handles.arm)
    text = compare.table(results)
    with OutputDirectory(out) as staging:
        write_file(staging / "comparison.md", lambda p: p.write_text(text + "\n"))
        rows = [{"scenario": n, "method": m, **r} for (n, m), r in results.items()]
        write_json(staging / "comparison.json", rows)
        compare.figure(staging / "force_aware_push.png", series)
    print(json_text(rows) if json_ else text)
    print(f"wrote {out}/comparison.md, comparison.json, force_aware_push.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
