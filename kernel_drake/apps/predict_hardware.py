"""Predict the paper's push deviations on realistic hardware: for each of the three push experiments,
--draws seeded draws of `hardware: {profile: realistic}` (models/README.md: the magnitudes and
their sources) → median and 5-95 % band of every number the paper reports for it, and a
one-at-a-time ablation (each imperfection alone, --ablation-draws seeds, at 1×, 3× and 10× its
profile magnitude). Runs on the study engine (Dask: a LocalCluster of --workers processes, or the
running scheduler at --scheduler); each point is kept in --out (default out/studies/hardware/), so
a rerun computes only new points. Writes the cache --cache (default
diagrams/predictions/hardware_realistic.json, shipped), which `kernel-drake reproduce` reads.
"""

import sys
from pathlib import Path

from kernel_drake.apps.cli import (
    ArgumentParser,
    add_cluster_arguments,
    add_json_argument,
    add_out_argument,
    check_cluster_arguments,
    json_result,
    run_guarded,
    worker_count,
)
from kernel_drake.apps.launch import lazy
from kernel_drake.outputs import OutputError, write_json

hardware_prediction = lazy("kernel_drake.experiments.hardware_prediction")
paper = lazy("kernel_drake.experiments.paper")
runner = lazy("kernel_drake.studies.runner")
store = lazy("kernel_drake.studies.store")


def run(*, draws: int, ablation_draws: int, out_dir, cache, workers=None, scheduler=None, log=print) -> dict:
    """Compute the prediction, write it to `cache`, return it."""
    cache = hardware_prediction.CACHE if cache is None else cache
    store.StudyStore(out_dir).check()  # absent, empty or ours (its marker), never a file or a link
    if Path(cache).is_symlink() or (Path(cache).exists() and not Path(cache).is_file()):
        raise OutputError(f"{cache}: exists and is not a regular file; give a file path")
    with runner.cluster_client(workers=workers, scheduler=scheduler) as client:
        store.StudyStore(out_dir).open()
        prediction = hardware_prediction.predict(draws=draws, ablation_draws=ablation_draws, out_dir=Path(out_dir),
                                                 client=client, log=log)  # fmt: skip
    write_json(Path(cache), prediction)
    rows = [dict(r) for e in prediction["experiments"].values() for r in e["rows"]]
    for r in hardware_prediction.attach(rows, prediction):
        log(
            f"{r['experiment']}: {r['quantity']}: paper {r['paper']:g} {r['unit']}, realistic {paper.realistic_band(r)}"
        )
    log(f"wrote {cache}")
    return prediction


def main(argv=None, prog: str = "predict_hardware") -> int:
    """The `kernel-drake predict-hardware` command: parse `argv`, run, return the exit code."""
    parser = ArgumentParser(prog=prog, description=__doc__)
    parser.add_argument("--draws", type=worker_count, default=50, help="seeded draws per experiment (default 50)")
    parser.add_argument("--ablation-draws", type=worker_count, default=10, help="seeds per ablation point (default 10)")
    add_out_argument(parser, "out/studies/hardware", shown="out/studies/hardware, the studies' point store")
    parser.add_argument("--cache", help="the result file to write (default: the shipped cache, diagrams/predictions/)")
    add_cluster_arguments(parser)
    add_json_argument(parser, what="the prediction written to the cache; the progress goes to stderr")
    args = parser.parse_args(argv)
    check_cluster_arguments(parser, args)

    def body() -> int:
        json_result(args.json, lambda: run(draws=args.draws, ablation_draws=args.ablation_draws, out_dir=args.out,
                                           cache=args.cache, workers=args.workers, scheduler=args.scheduler))  # fmt: skip
        return 0

    return run_guarded(prog, body)


if __name__ == "__main__":
    sys.exit(main())
