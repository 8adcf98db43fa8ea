"""How long a study takes to expand before its first point runs (`kernel_drake.studies.points.expand`):
every point resolved, validated and keyed. Two studies of the paper's frontal push: a 10,000 × 10
grid (push peak × re-anchoring period: 100,000 points, the bound) and 1,000 random points (push peak
and re-anchoring period drawn). Prints wall and CPU seconds of each; run it on a quiet machine:

    python -m benchmarks.expansion            # both
    python -m benchmarks.expansion --grid 2000  # a smaller grid: 2,000 × 10
"""

import argparse
import tempfile
import time
from pathlib import Path

from kernel_drake.data import DIAGRAMS_DIR
from kernel_drake.studies.points import expand
from kernel_drake.studies.spec import load_study

BASE = DIAGRAMS_DIR / "paper_frontal_push.yaml"
PERIODS = "[0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]"


def grid_text(peaks: int) -> str:
    """A grid of `peaks` push peaks × 10 re-anchoring periods."""
    values = ", ".join(f"{5 + i * 0.001:.3f}" for i in range(peaks))
    return (f"name: grid\nbase: {BASE}\nmode: grid\naxes:\n  - field: pushes[0].peak_N\n    values: [{values}]\n"
            f"  - field: kernel.period_s\n    values: {PERIODS}\n")  # fmt: skip


def random_text(samples: int) -> str:
    """`samples` random points: the push peak uniform in 1-50 N, the period log-uniform in 0.1-1 s."""
    return (f"name: random\nbase: {BASE}\nmode: random\nsamples: {samples}\naxes:\n"
            "  - field: pushes[0].peak_N\n    range: {start: 1, stop: 50, num: 2}\n"
            "  - field: kernel.period_s\n    logrange: {start: 0.1, stop: 1.0, num: 2}\n")  # fmt: skip


def timed(text: str, folder: Path) -> tuple[int, float, float]:
    """(points, wall s, CPU s) of expanding the study `text`."""
    path = folder / "study.yaml"
    path.write_text(text)
    study = load_study(path)
    wall, cpu = time.perf_counter(), time.process_time()
    points = expand(study)
    return len(points), time.perf_counter() - wall, time.process_time() - cpu


def main(argv=None) -> int:
    """Time the two expansions and print one line each."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--grid", type=int, default=10_000, help="push peaks of the grid (× 10 periods)")
    parser.add_argument("--random", type=int, default=1000, help="random points")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as folder:
        for label, text in (("grid", grid_text(args.grid)), ("random", random_text(args.random))):
            n, wall, cpu = timed(text, Path(folder))
            print(
                f"{label}: {n:,} points expanded in {wall:.1f} s wall, {cpu:.1f} s CPU ({1e3 * cpu / n:.2f} ms a point)"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
