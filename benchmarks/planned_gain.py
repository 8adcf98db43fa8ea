"""The planned law's gain on the 8-joint arm over a subset of the default envelope's directions.

Runs the force envelope's search (`kernel_drake.experiments.envelope`) for the method `planned` on
diagrams/arm8_frontal_push.yaml (the arm of `kernel-drake force-envelope --arm 8`, with its base
override `servo.force_feedforward=last_link`) over `--per-group` directions whose best posture is
≥ 1.5 × q0's static limit (the far ones) and as many at 1.1-1.5 × (spread evenly over the default
`directions(100)` in their order), once per variant:

* ``planned``: the method as `METHODS["planned"]` states it;
* ``keep``: the law as it was before the timed rule (`kernel.planned.rule=keep`, rates capped at
  1 rad/s, their changes at 2 rad/s², every joint up to its velocity limit, 50 ms anchors).

It prints per direction the static limits at q0 and at the best posture, the held force, held /
holding still's (holding still's held force taken as `HOLD_STILL_RATIO` × the static limit at q0,
measured over the default directions, docs/envelope.md) and held / best, then per variant the
median gain and the counts the 8-joint goal asks for. The trials are kept in a study store under
`--out` (a rerun reuses them) and the rows in `--out`/planned_gain.json.

    python -m benchmarks.planned_gain --per-group 8 --workers 1
"""

import argparse
import json
from pathlib import Path

import numpy as np

from kernel_drake.experiments import envelope
from kernel_drake.experiments.envelope_methods import METHODS, Settings
from kernel_drake.studies.runner import cluster_client
from kernel_drake.studies.store import StudyStore

ROOT = Path(__file__).resolve().parents[1]
ARM8 = ROOT / "diagrams" / "arm8_frontal_push.yaml"
BASE = ("servo.force_feedforward=last_link",)  # the force-envelope command's base override
HOLD_STILL_RATIO = 0.9966  # holding still's held force / the static limit at q0 (docs/envelope.md)
VARIANTS = {
    "planned": (),
    "keep": (
        "kernel.period_s=0.05",
        "kernel.planned.rule=keep",
        "kernel.rate_rad_per_s=[1.0, 1.0]",
        "kernel.planned.max_rate_change_rad_per_s2=2.0",
        "kernel.planned.velocity_fraction=1.0",
    ),
}


def subset(case, per_group: int) -> list[int]:
    """`per_group` direction indices whose best / q0 is ≥ 1.5, then as many at 1.1-1.5, evenly spread."""
    ratio = case.static.best_N / case.static.at_q0_N
    chosen = []
    for group in (np.flatnonzero(ratio >= 1.5), np.flatnonzero((ratio >= 1.1) & (ratio < 1.5))):
        picks = np.unique(np.linspace(0, len(group) - 1, min(per_group, len(group))).round().astype(int))
        chosen += [int(group[k]) for k in picks]
    return chosen


def run(*, out: Path, per_group: int, variants, workers: int, overrides=()) -> dict:
    """Search every variant (its overrides, then `overrides`) over the subset; returns {variant: rows}."""
    labelled = envelope.directions(100)
    chosen = subset(envelope.ArmCase.load("8", ARM8, [v for _, v in labelled]), per_group)
    picked = [labelled[i] for i in chosen]
    case = envelope.ArmCase.load("8", ARM8, [v for _, v in picked])  # its static envelope in the subset's order
    settings = Settings()
    results = {}
    with cluster_client(workers=workers, dashboard_address=None) as client:
        store = StudyStore(out / "trials").open()
        for variant in variants:
            extra = (*BASE, *VARIANTS[variant], *overrides)
            rows = envelope.searches([case], ["planned"], picked, settings)
            envelope.check_trials(rows, settings, extra)
            envelope.run_searches(
                client, store, rows, settings, extra=extra, log=lambda line, v=variant: print(v, line)
            )
            results[variant] = [_row(case, row) for row in rows]
    return results


def _row(case, row) -> dict:
    q0, best = float(case.static.at_q0_N[row.index]), float(case.static.best_N[row.index])
    held = row.bisection.held_N
    return {"direction": row.label, "q0_N": q0, "best_N": best, "best_ratio": best / q0, "held_N": held,
            "gain": held / (HOLD_STILL_RATIO * q0), "of_best": held / best, "trials": len(row.bisection.trials),
            "stop": row.bisection.stop_reason()}  # fmt: skip


def report(results: dict) -> None:
    """Print the rows and each variant's summary."""
    for variant, rows in results.items():
        print(f"\n{variant}: direction, q0 N, best N (× q0), held N, held / holding still, held / best, trials")
        for r in rows:
            print(f"  {r['direction']:>10} {r['q0_N']:7.1f} {r['best_N']:7.1f} ({r['best_ratio']:.2f}) {r['held_N']:7.1f} "
                  f"{r['gain']:6.3f} {r['of_best']:6.3f} {r['trials']:3d}  {r['stop'][:70]}")  # fmt: skip
        for name, group in (("≥ 1.5 ×", [r for r in rows if r["best_ratio"] >= 1.5]),
                            ("1.1-1.5 ×", [r for r in rows if r["best_ratio"] < 1.5]), ("all", rows)):  # fmt: skip
            gains = [r["gain"] for r in group]
            print(f"  {variant} {name}: {len(group)} directions, median gain {np.median(gains):.3f}, "
                  f"{sum(g >= 1.25 for g in gains)} at ≥ 1.25 ×, {sum(r['of_best'] >= 0.9 for r in group)} at ≥ 90 % "
                  f"of the best")  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=Path, default=Path("planned_gain"), help="trials and planned_gain.json here")
    parser.add_argument("--per-group", type=int, default=8, help="directions per group (default 8)")
    parser.add_argument("--variants", default="keep,planned", help="comma-separated: keep, planned")
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--set", action="append", default=[], help="an override of every variant's trials (repeatable)")
    args = parser.parse_args()
    variants = args.variants.split(",")
    unknown = [v for v in variants if v not in VARIANTS]
    if unknown:
        parser.error(f"--variants: unknown {', '.join(unknown)}; one of {', '.join(VARIANTS)}")
    print("planned:", " ".join(METHODS["planned"].overrides), f"rates {METHODS['planned'].rate_rad_per_s} rad/s")
    args.out.mkdir(parents=True, exist_ok=True)
    results = run(out=args.out, per_group=args.per_group, variants=variants, workers=args.workers, overrides=args.set)
    (args.out / "planned_gain.json").write_text(json.dumps(results, indent=1))
    report(results)


if __name__ == "__main__":
    main()
