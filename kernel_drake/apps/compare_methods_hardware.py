"""The paper's method, ours (projected anchors with pose feedback) and the pseudo-inverse baseline
under the paper's three pushes, ideal and on realistic hardware (--draws seeded draws of
`hardware: {profile: realistic}`): does the ranking of the ideal world survive? On the study engine
(a LocalCluster of --workers processes, or --scheduler); writes --out/summary.md and results.json
(default out/methods_hardware/), the scenarios in --out/scenarios/ and the points in --out/studies/,
which a rerun reuses. --out is written as a whole (`kernel_drake.outputs.OutputDirectory`: absent,
empty or one this command wrote; staged beside it and swapped in at the end, the previous points
carried over): every scenario is checked and the cluster reached before anything is written, a
failed or interrupted run leaves the previous outputs as they were, and no file is written through
a link.
"""

import sys

from kernel_drake.apps.cli import (
    ArgumentParser,
    add_cluster_arguments,
    add_json_argument,
    add_out_argument,
    check_cluster_arguments,
    json_result,
    positive_seconds,
    run_guarded,
    worker_count,
)
from kernel_drake.apps.launch import lazy
from kernel_drake.outputs import OutputDirectory, write_file, write_json

methods_hardware = lazy("kernel_drake.experiments.methods_hardware")
runner = lazy("kernel_drake.studies.runner")

KEPT = ("studies",)  # the point store, carried over into the next run's outputs


def run(*, draws: int, duration_s: float, out_dir, workers=None, scheduler=None, log=print) -> dict:
    """Rank the methods ideal and on `draws` realistic draws on a Dask cluster; writes results.json and summary.md in
    `out_dir`, logs the summary and returns the result."""
    out = OutputDirectory(out_dir, carry=KEPT).check()  # absent, empty or ours (its marker), never a file or a link
    methods_hardware.check_inputs(duration_s)  # nothing is written before the inputs are valid
    with runner.cluster_client(workers=workers, scheduler=scheduler) as client, out as staging:
        result = methods_hardware.compare(draws=draws, duration_s=duration_s, out_dir=staging, client=client, log=log)
        text = methods_hardware.markdown(result)
        write_json(staging / "results.json", result)
        write_file(staging / "summary.md", lambda p: p.write_text(text))
    log(text)
    return result


def main(argv=None, prog: str = "compare_methods_hardware") -> int:
    """The `kernel-drake compare-hardware` command: parse `argv`, run, return the exit code."""
    parser = ArgumentParser(prog=prog, description=__doc__)
    parser.add_argument("--draws", type=worker_count, default=10, help="realistic draws per method and push")
    parser.add_argument("--duration", type=positive_seconds, default=3.0, help="seconds per run (default 3)")
    add_out_argument(parser, "out/methods_hardware")
    add_cluster_arguments(parser)
    add_json_argument(parser, what="results.json's content; the progress goes to stderr")
    args = parser.parse_args(argv)
    check_cluster_arguments(parser, args)

    def body() -> int:
        json_result(args.json, lambda: run(draws=args.draws, duration_s=args.duration, out_dir=args.out,
                                           workers=args.workers, scheduler=args.scheduler))  # fmt: skip
        return 0

    return run_guarded(prog, body)


if __name__ == "__main__":
    sys.exit(main())
