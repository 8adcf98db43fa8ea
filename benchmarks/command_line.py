"""How fast the `kernel-drake` command answers when it has nothing to simulate: `--help`, every
command's `--help`, `list`, `show`, `validate` of a bad file and the input errors (an unknown
scenario, a `--set` typo, a bad field, a bad `--out`). Each is a fresh `python -m kernel_drake`
process; the figures are the best of --repeat wall times (and that process's CPU time), which the
machine's other work inflates least, and how many modules it imports (`-X importtime`), which that
work does not change. Not part of `python -m benchmarks`: run it on its own,

    python -m benchmarks.command_line [--repeat 3] [--root CHECKOUT ...]

from a checkout (`--root`, repeatable: the checkouts whose package is timed, interleaved; default
this one). Prints a markdown table and the load average."""

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from kernel_drake.apps import COMMANDS

ROOT = Path(__file__).resolve().parents[1]


def cases(tmp: Path) -> list[tuple[str, list[str]]]:
    """(label, arguments of `python -m kernel_drake`) of every timed command."""
    bad = tmp / "bad.yaml"
    bad.write_text("pushes: [{direction: nowhere}]\n")
    blocker = tmp / "a_file"
    blocker.write_text("")
    rows = [("--help", ["--help"])]
    rows += [(f"{name} --help", [name, "--help"]) for name in COMMANDS]
    rows += [
        ("list", ["list"]),
        ("show paper_frontal_push", ["show", "paper_frontal_push"]),
        (
            "show paper_frontal_push --set pushes[0].peak_N=20",
            ["show", "paper_frontal_push", "--set", "pushes[0].peak_N=20"],
        ),
        ("validate bad.yaml (a bad field)", ["validate", str(bad)]),
        ("run nosuch (unknown scenario)", ["run", "nosuch"]),
        (
            "run paper_frontal_push --set pushes[0].peak_n=20 (typo)",
            ["run", "paper_frontal_push", "--set", "pushes[0].peak_n=20"],
        ),
        ("run bad.yaml (a bad field)", ["run", str(bad)]),
        ("run paper_frontal_push --out a_file (bad --out)", ["run", "paper_frontal_push", "--out", str(blocker)]),
    ]
    return rows


def modules_imported(args: list[str], root: Path) -> int:
    """How many modules `python -m kernel_drake ARGS` imports (`-X importtime`): what the load of
    the machine does not change."""
    env = {**os.environ, "PYTHONPATH": str(root)}
    run = subprocess.run([sys.executable, "-X", "importtime", "-m", "kernel_drake", *args], env=env, cwd=root,
                         capture_output=True, text=True)  # fmt: skip
    return run.stderr.count("import time:") - 1  # less the header line


def timed(args: list[str], root: Path, repeat: int) -> tuple[float, float, int, int]:
    """(best wall s, its CPU s, exit code, modules imported) of `python -m kernel_drake ARGS` over
    `repeat` runs."""
    env = {**os.environ, "PYTHONPATH": str(root)}
    best = (float("inf"), 0.0, 0)
    for _ in range(repeat):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        start = time.perf_counter()
        code = subprocess.run(
            [sys.executable, "-m", "kernel_drake", *args], env=env, cwd=root, capture_output=True
        ).returncode
        wall = time.perf_counter() - start
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
        best = min(best, (wall, cpu, code))
    return (*best, modules_imported(args, root))


def main(argv=None) -> int:
    """Time every case in every checkout (--root, repeatable: interleaved, so that the machine's
    load changes them alike); print the table."""
    parser = argparse.ArgumentParser(prog="python -m benchmarks.command_line", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    parser.add_argument("--repeat", type=int, default=3, help="runs per command; the best is kept (default 3)")
    parser.add_argument("--root", type=Path, action="append", help="a checkout to time (default: this one)")
    args = parser.parse_args(argv)
    roots = args.root or [ROOT]
    load = os.getloadavg()
    with tempfile.TemporaryDirectory() as tmp:
        rows = [(label, [timed(a, root, args.repeat) for root in roots]) for label, a in cases(Path(tmp))]
    loads = " ".join(f"{x:.2f}" for x in (*load, *os.getloadavg()))
    print(f"best of {args.repeat}; load average (1, 5, 15 min) at the start and the end: {loads}\n")
    head = " | ".join(f"{r.name}: wall s | CPU s | exit | modules" for r in roots)
    print(f"| command | {head} |\n|---|" + "---|---|---|---|" * len(roots))
    for label, results in rows:
        cells = " | ".join(f"{w:.2f} | {c:.2f} | {code} | {m}" for w, c, code, m in results)
        print(f"| `{label}` | {cells} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
