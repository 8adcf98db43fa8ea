"""Run a study — a sweep of scenarios (a base scenario, axes of field values; diagrams/studies/) — on
Dask, and write into --out (default out/studies/<name>/): points/<key>.json as each point finishes,
results.csv (one row per point: its axis values, status, reason, metrics, wall time), study.json
(the study and the environment) and plots/ at the end.

Without --scheduler it starts a LocalCluster on this machine (worker processes, one thread each,
--workers of them, default one per core) and closes it at the end. With --scheduler
tcp://HOST:PORT it submits to a running cluster, for example one started on this machine with

    dask scheduler --host 127.0.0.1 --port 8786
    dask worker tcp://127.0.0.1:8786 --nthreads 1      (once per worker process)

(every worker needs kernel_drake installed; DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES=1 where
the scheduler starts makes a point whose worker dies run again once, as on a LocalCluster).

A rerun resumes: a point whose file is on disk is not run again (--fresh runs every point again).
A point that is invalid, blows up, stops on a criterion of its scenario or raises is a row with its
status and reason, not a failure of the study (exit 0). A bad study file or argument exits 2 with
one line, an output that cannot be written 4, a cluster that stops answering (no point finished
for --point-timeout) 3, Ctrl-C 130 (the points finished so far kept, in results.csv too).
"""

import sys

from kernel_drake.apps.cli import (
    ArgumentParser,
    add_cluster_arguments,
    add_json_argument,
    add_out_argument,
    add_set_argument,
    check_cluster_arguments,
    json_stdout,
    json_text,
    positive_seconds,
    run_guarded,
)
from kernel_drake.apps.launch import EXIT_INTERRUPTED, lazy
from kernel_drake.config import read_text
from kernel_drake.experiments.study_evaluations import STUDY_EVALUATIONS
from kernel_drake.outputs import markdown_table
from kernel_drake.sim.scenario import load_scenario
from kernel_drake.studies import spec

runner = lazy("kernel_drake.studies.runner")
store = lazy("kernel_drake.studies.store")


def report(table, study) -> str:
    """The status counts and, per metric, the range over the points that ran to the end."""
    counts = store.status_counts(table)
    lines = [markdown_table(("status", "points"), [(s, counts[s]) for s in spec.STATUSES])]
    ok = table[table["status"] == "ok"]
    missing = [m for m in study.metric_paths() if len(ok) and ok[m].isna().all()]
    if missing:
        lines.append(f"note: in no point's summary (a misspelt path?): {', '.join(missing)}")
    return "\n".join(lines)


def with_overrides(study, overrides):
    """`study` with the command line's `overrides` (PATH=VALUE) after its own `set`; a bad one is an
    error naming the --set argument, before any point runs."""
    if overrides:
        load_scenario(study.base_path, overrides=overrides)  # the --set checked on the base scenario
        study.set = [*study.set, *overrides]
    return study


def main(argv=None, prog: str = "run_study") -> int:
    """The `kernel-drake study` command: parse `argv`, run, return the exit code."""
    parser = ArgumentParser(prog=prog, description=__doc__)
    parser.add_argument("study", help="study YAML file, or the name of a shipped study (diagrams/studies/)")
    add_out_argument(parser, None, shown="out/studies/<name>")
    add_cluster_arguments(parser)
    add_set_argument(parser, scope="of the base scenario, after the study's own set and before its axes")
    parser.add_argument("--fresh", action="store_true", help="run every point again, even those on disk")
    parser.add_argument("--no-plots", action="store_true", help="do not write plots/")
    add_json_argument(parser, what="the status counts and where the results are")
    parser.add_argument("--point-timeout", type=positive_seconds, metavar="SECONDS",
                        help="stop (exit 3, the points done kept) if no point finishes for this long (default: the "
                             "longest stop.max_wall_time_s of the points + 60 s)")  # fmt: skip
    args = parser.parse_args(argv)
    check_cluster_arguments(parser, args)

    def body() -> int:
        read_text(
            spec.study_file(args.study), error=spec.StudyError
        )  # a missing file: said before the evaluations load
        study = with_overrides(spec.load_study(args.study, STUDY_EVALUATIONS), args.set)
        try:
            with json_stdout(args.json) as stdout:
                table = runner.run_study(study, out_dir=args.out, evaluations=STUDY_EVALUATIONS, workers=args.workers, scheduler=args.scheduler,
                                  fresh=args.fresh, plots=not args.no_plots, point_timeout_s=args.point_timeout)  # fmt: skip
        except KeyboardInterrupt:
            print(f"{prog}: interrupted (Ctrl-C): the points finished so far are kept; rerun to continue",
                  file=sys.stderr)  # fmt: skip
            return EXIT_INTERRUPTED
        out = table.attrs["out_dir"]
        if args.json:
            print(json_text({"status_counts": store.status_counts(table), "ran": table.attrs["ran"],
                             "reused": table.attrs["reused"], "out_dir": str(out)}), file=stdout)  # fmt: skip
            return 0
        print(report(table, study))
        print(f"ran {table.attrs['ran']} points, reused {table.attrs['reused']}; wrote {out}/results.csv, "
              f"{out}/study.json, {out}/points/" + (f", {out}/plots/" if not args.no_plots else ""))  # fmt: skip
        return 0

    return run_guarded(prog, body)


if __name__ == "__main__":
    sys.exit(main())
