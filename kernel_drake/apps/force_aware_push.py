"""Holding still, the paper's linear law (both senses) and the force-aware kernel law under a push
ramped to 1.5 × the start posture's static limit (default: diagrams/force_aware_push.yaml and
diagrams/force_aware_push_arm8.yaml; --set PATH=VALUE changes every scenario, e.g.
--set pushes[0].peak_N=145.1 ramps the 7-joint one to 1.75 ×). Writes comparison.md, comparison.json and
force_aware_push.png into --out: per scenario and method, the start's static limit, the push held
(criterion: 5 mrad, 2 mm from the reference pose, no saturation > 10 ms), the max deviations, the
longest saturation, the final torque margin and the final posture's static limit. The runs are
points on the study engine (Dask: a LocalCluster of --workers processes, default one per core, or
the running scheduler at --scheduler tcp://HOST:PORT) with its progress display; the last line
names the folder and what it holds.
"""

import sys
from pathlib import Path

from kernel_drake.apps.cli import (
    ArgumentParser,
    add_cluster_arguments,
    add_json_argument,
    add_out_argument,
    add_set_argument,
    check_cluster_arguments,
    json_result,
    run_guarded,
)
from kernel_drake.apps.launch import lazy
from kernel_drake.data import DIAGRAMS_DIR, scenario_file
from kernel_drake.outputs import OutputDirectory, write_file, write_json, wrote_line
from kernel_drake.sim.scenario import load_scenario

compare = lazy("kernel_drake.experiments.force_aware_compare")
scenario_set = lazy("kernel_drake.studies.scenario_set")

DEFAULTS = [str(DIAGRAMS_DIR / "force_aware_push.yaml"), str(DIAGRAMS_DIR / "force_aware_push_arm8.yaml")]


def main(argv=None, prog: str = "force_aware_push") -> int:
    """The `kernel-drake force-aware` command: parse `argv`, run, return the exit code."""
    parser = ArgumentParser(prog=prog, description=__doc__)
    parser.add_argument("scenarios", nargs="*", default=DEFAULTS, help="force-aware scenario YAMLs (default: both)")
    add_out_argument(parser, "out/force_aware_push")
    add_set_argument(parser, scope="of every scenario, before the methods' own kernel overrides")
    add_json_argument(parser, what="the rows of comparison.json; the progress goes to stderr")
    add_cluster_arguments(parser)
    args = parser.parse_args(argv)
    check_cluster_arguments(parser, args)

    def body() -> int:
        json_result(args.json, lambda: run(scenarios=args.scenarios, out=Path(args.out), overrides=args.set,
                                           workers=args.workers, scheduler=args.scheduler))  # fmt: skip
        return 0

    return run_guarded(prog, body)


def run(*, scenarios, out: Path, overrides=(), workers=None, scheduler=None, log=print) -> list[dict]:
    """Simulate every scenario (with `overrides`) with every method, as study points (a LocalCluster
    of `workers`, or the scheduler at `scheduler`), write the comparison, print its table; its rows."""
    paths = [scenario_file(path) for path in scenarios]
    for path in paths:  # a bad file, field or --out: said before the simulation modules load
        load_scenario(path, overrides=list(overrides))
    OutputDirectory(out).check()
    loaded = []
    for path in paths:
        for method in compare.METHODS:
            mine = compare.method_scenario_overrides(path, method, overrides)
            loaded.append((path, load_scenario(path, overrides=mine), mine))
    points = scenario_set.run_scenarios(loaded, compare.FORCE_AWARE, workers=workers, scheduler=scheduler,
                                        label="force-aware", log=log)  # fmt: skip
    results, series = {}, {}
    methods = [m for _ in paths for m in compare.METHODS]
    for (_, scenario, _), method, point in zip(loaded, methods, points):
        results[(scenario.name, method)] = point["record"]["summary"]["result"]
        series.setdefault(scenario.name, {})[method] = point["arrays"]["series"]
    text = compare.table(results)
    with OutputDirectory(out) as staging:
        write_file(staging / "comparison.md", lambda p: p.write_text(text + "\n"))
        rows = [{"scenario": n, "method": m, **r} for (n, m), r in results.items()]
        write_json(staging / "comparison.json", rows)
        compare.figure(staging / "force_aware_push.png", series)
    log(text)
    log(wrote_line(out, ["comparison.json", "comparison.md", "force_aware_push.png"]))
    return rows


if __name__ == "__main__":
    sys.exit(main())
