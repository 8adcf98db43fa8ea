"""Draw a finished run's figures again from its saved logs, without simulating, into --out (default
RUN_DIR/plots/, written all together): from a `kernel-drake run` folder (its logs.npz) the figures
of `run --plots` (joints, orientation, tool position, sensor wrench), from a `kernel-drake
reproduce` folder (its logs/<experiment>.npz) the paper's Figs. 3-15. The logs are read as
untrusted input: a file that is not what a run wrote is one line and exit 2."""

import sys
from pathlib import Path

from kernel_drake.apps.cli import ArgumentParser, add_out_argument, run_guarded
from kernel_drake.apps.launch import lazy
from kernel_drake.config import InputError
from kernel_drake.experiments.paper import EXPERIMENTS
from kernel_drake.outputs import OutputDirectory, wrote_line
from kernel_drake.readback import ReadBackError

paper_figures = lazy("kernel_drake.experiments.paper_figures")
plots = lazy("kernel_drake.viz.plots")
results = lazy("kernel_drake.sim.results")


def saved_logs(run_dir) -> tuple[str, list[Path]]:
    """("run", [its logs.npz]) or ("reproduce", [each experiment's logs/<name>.npz]) of `run_dir`;
    an InputError naming the folder when it holds neither."""
    folder = Path(run_dir)
    if not folder.is_dir():
        raise InputError(f"{folder}: not a folder (the --out of `kernel-drake run` or `reproduce`)")
    if (folder / "logs.npz").exists():
        return "run", [folder / "logs.npz"]
    if (folder / "logs").is_dir():
        files = [folder / "logs" / f"{name}.npz" for name in EXPERIMENTS]
        missing = [f.name for f in files if not f.exists()]
        if missing:
            raise InputError(f"{folder / 'logs'}: no {', '.join(missing)} (a reproduce folder has all five)")
        return "reproduce", files
    raise InputError(f"{folder}: no logs.npz (a run's folder) and no logs/ (a reproduce folder)")


def plot(run_dir, out_dir=None) -> tuple[Path, list[Path]]:
    """Draw the figures of the run (or the reproduction) in `run_dir` into `out_dir` (default
    `run_dir`/plots); returns the folder and the figures' paths."""
    kind, files = saved_logs(run_dir)
    out = Path(out_dir) if out_dir is not None else Path(run_dir) / "plots"
    OutputDirectory(out).check()
    try:
        runs = [results.Run.load(f) for f in files]  # every file read before anything is written
    except ReadBackError as error:
        raise InputError(str(error)) from None
    with OutputDirectory(out) as staging:
        if kind == "run":
            drawn = plots.figure_set(runs[0], staging)
        else:
            drawn = paper_figures.write_figures(dict(zip(EXPERIMENTS, runs, strict=True)), staging)
    return out, [out / path.name for path in drawn]


def main(argv=None, prog: str = "plot_run") -> int:
    """The `kernel-drake plot` command: parse `argv`, draw, return the exit code."""
    parser = ArgumentParser(prog=prog, description=__doc__)
    parser.add_argument("run_dir", metavar="RUN_DIR", help="the --out folder of `kernel-drake run` or `reproduce`")
    add_out_argument(parser, None, shown="RUN_DIR/plots")
    args = parser.parse_args(argv)

    def body() -> int:
        out, drawn = plot(args.run_dir, args.out)
        print(wrote_line(out, [path.name for path in drawn]))
        return 0

    return run_guarded(prog, body)


if __name__ == "__main__":
    sys.exit(main())
