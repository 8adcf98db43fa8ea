"""How fast the `kernel-drake` command answers when it has nothing to simulate: `--help`, every
command's `--help`, `list`, `show`, `validate` of a bad file and the input errors (an unknown
scenario, a `--set` typo, a bad field, a bad `--out`). Each is a fresh `python -m kernel_drake`
process; the figure is the best of --repeat wall times (and that process's CPU time), which the
machine's other work inflates least. Not part of `python -m benchmarks`: run it on its own,

    python -m benchmarks.command_line [--repeat 3] [--root CHECKOUT]

from a checkout (`--root`: the checkout whose package is timed, default this one). Prints a
markdown table and the load average."""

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


def timed(args: list[str], root: Path, repeat: int) -> tuple[float, float, int]:
    """(best wall s, its CPU s, exit code) of `python -m kernel_drake ARGS` over `repeat` runs."""
    env = {**os.environ, "PYTHONPATH": str(root)}
    best = (float("inf"), 0.0, 0)
    for _ in range(repeat):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        start = time.perf_counter()
        code = subprocess.run([sys.executable, "-m", "kernel_drake", *args], env=env, capture_output=True).returncode
        wall = time.perf_counter() - start
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
        best = min(best, (wall, cpu, code))
    return best


def main(argv=None) -> int:
    """Time every case; print the table."""
    parser = argparse.ArgumentParser(prog="python -m benchmarks.command_line", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    parser.add_argument("--repeat", type=int, default=3, help="runs per command; the best is kept (default 3)")
    parser.add_argument("--root", type=Path, default=ROOT, help="the checkout to time (default: this one)")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        rows = [(label, *timed(a, args.root, args.repeat)) for label, a in cases(Path(tmp))]
    print(f"{args.root}: best of {args.repeat}, load average {' '.join(f'{x:.2f}' for x in os.getloadavg())}\n")
    print("| command | wall s | CPU s | exit |\n|---|---|---|---|")
    for label, wall, cpu, code in rows:
        print(f"| `{label}` | {wall:.2f} | {cpu:.2f} | {code} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
