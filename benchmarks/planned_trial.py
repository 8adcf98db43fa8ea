"""One force-envelope trial of the planned law on the 8-joint arm, with the tool's deviation.

The trial of `kernel-drake force-envelope --arm 8 --methods planned` in one direction (a label of
the default `directions(100)`: sphere000-sphere099, frontal, below, left) to `--peak` × the best
posture's static limit, its push rising at the static limit at q0 over 3 s, with the envelope's
base override `servo.force_feedforward=last_link`, the method's overrides and then each VARIANT's
(`;`-separated overrides; "" for none). It prints, per variant, why and when the run stopped and
the push then, the largest deviation of the measured tool orientation from the theoretical one
(the held criterion's, 5 mrad) and of the theoretical one from the held pose (the desired
segments' own departure from the self-motion), and the largest desired joint rate.

    python -m benchmarks.planned_trial sphere028 "kernel.period_s=0.05" "kernel.period_s=0.02"
"""

import argparse
import time
from pathlib import Path

import numpy as np

from kernel_drake.experiments import envelope
from kernel_drake.experiments.envelope_methods import Settings
from kernel_drake.sim.builder import simulate
from kernel_drake.sim.scenario import loads_scenario

ROOT = Path(__file__).resolve().parents[1]
ARM8 = ROOT / "diagrams" / "arm8_frontal_push.yaml"
BASE = ("servo.force_feedforward=last_link",)  # the force-envelope command's base override
SETTINGS = Settings()


def trial(case, index: int, vector, peak_N: float, extra, settings=SETTINGS) -> dict:
    """Run the planned law's trial to `peak_N` in direction `index` of `case` with the overrides `extra`."""
    rate = envelope.search_rate_N_per_s(float(case.static.at_q0_N[index]), "planned", settings)
    overrides = envelope.trial_overrides(case, "planned", vector, peak_N, settings, (*BASE, *extra), rate_N_per_s=rate)
    start = time.perf_counter()
    run = simulate(loads_scenario(case.text, source=case.path, overrides=overrides))
    angle, _ = run.deviation()
    stop = run.stats.get("stopped_early") or {}
    end_s = float(run.t_s[-1])
    push_N = rate * max(0.0, min(stop.get("at_s", end_s), settings.start_s + peak_N / rate) - settings.start_s)
    return {"wall_s": time.perf_counter() - start, "end_s": end_s, "push_N": push_N,
            "deviation_mrad": 1e3 * float(angle.max()),
            "theoretical_mrad": 1e3 * float(run.orientation_error_rad["theoretical"].max()),
            "joint_rate_rad_per_s": float(np.abs(run.v_d_rad_per_s).max()),
            "stop": stop.get("reason", "held")}  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("direction", help="a label of the default directions (sphere028, below, ...)")
    parser.add_argument("variants", nargs="*", default=[""], help="';'-separated overrides per run")
    parser.add_argument("--peak", type=float, default=1.0, help="the peak / the best posture's static limit")
    args = parser.parse_args()
    labelled = dict(envelope.directions(100))
    if args.direction not in labelled:
        parser.error(f"direction {args.direction!r}: not one of the default directions")
    vector = labelled[args.direction]
    case = envelope.ArmCase.load("8", ARM8, [vector])
    peak = args.peak * float(case.static.best_N[0])
    print(f"{args.direction}: static limit at q0 {case.static.at_q0_N[0]:.1f} N, best {case.static.best_N[0]:.1f} N, "
          f"peak {peak:.1f} N")  # fmt: skip
    for variant in args.variants:
        r = trial(case, 0, vector, peak, [o for o in variant.split(";") if o])
        print(f"[{variant}] to {r['end_s']:.3f} s (push {r['push_N']:.1f} N): deviation ≤ {r['deviation_mrad']:.2f} "
              f"mrad, theoretical ≤ {r['theoretical_mrad']:.2f} mrad, joint rates ≤ {r['joint_rate_rad_per_s']:.2f} "
              f"rad/s, {r['wall_s']:.1f} s wall; {r['stop']}")  # fmt: skip


if __name__ == "__main__":
    main()
