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

from kernel_drake.apps.cli import ArgumentParser, run_guarded
from kernel_drake.apps.run_study import add_cluster_arguments, check_cluster_arguments
from kernel_drake.data import DIAGRAMS_DIR
from kernel_drake.experiments import force_aware_compare as compare
from kernel_drake.outputs import OutputDirectory, write_file, write_json, wrote_line
from kernel_drake.sim.scenario import load_scenario
from kernel_drake.studies.scenario_set import run_scenarios

DEFAULTS = [str(DIAGRAMS_DIR / "force_aware_push.yaml"), str(DIAGRAMS_DIR / "force_aware_push_arm8.yaml")]


def main(argv=None, prog: str = "force_aware_push") -> int:
    """The `kernel-drake force-aware` command: parse `argv`, run, return the exit code."""
    parser = ArgumentParser(prog=prog, description=__doc__)
    parser.add_argument("scenarios", nargs="*", default=DEFAULTS, help="force-aware scenario YAMLs (default: both)")
    parser.add_argument("--out", default="out/force_aware_push", help="output directory (default: %(default)s)")
    parser.add_argument("--set", action="append", default=[], metavar="PATH=VALUE",
                        help="override a field of every scenario (before the methods' own kernel overrides)")  # fmt: skip
    add_cluster_arguments(parser)
    args = parser.parse_args(argv)
    check_cluster_arguments(parser, args)
    return run_guarded(prog, lambda: run(scenarios=args.scenarios, out=Path(args.out), overrides=args.set,
                                         workers=args.workers, scheduler=args.scheduler))  # fmt: skip


def run(*, scenarios, out: Path, overrides=(), workers=None, scheduler=None) -> int:
    """Simulate every scenario (with `overrides`) with every method, as study points (a LocalCluster
    of `workers`, or the scheduler at `scheduler`), write the comparison, print its table."""
    loaded = []
    for path in scenarios:
        for method in compare.METHODS:
            mine = compare.method_scenario_overrides(path, method, overrides)
            loaded.append((path, load_scenario(path, overrides=mine), mine))
    points = run_scenarios(loaded, compare.FORCE_AWARE, workers=workers, scheduler=scheduler, label="force-aware")
    results, series = {}, {}
    methods = [m for _ in scenarios for m in compare.METHODS]
    for (_, scenario, _), method, point in zip(loaded, methods, points):
        results[(scenario.name, method)] = point["record"]["summary"]["result"]
        series.setdefault(scenario.name, {})[method] = point["arrays"]["series"]
    text = compare.table(results)
    with OutputDirectory(out) as staging:
        write_file(staging / "comparison.md", lambda p: p.write_text(text + "\n"))
        write_json(staging / "comparison.json", [{"scenario": n, "method": m, **r} for (n, m), r in results.items()])
        compare.figure(staging / "force_aware_push.png", series)
    print(text)
    print(wrote_line(out, ["comparison.json", "comparison.md", "force_aware_push.png"]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
