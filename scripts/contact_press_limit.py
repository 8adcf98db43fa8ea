"""The most force the 8-joint arm presses a plate with (diagrams/contact_press_arm8.yaml), holding its
start posture (the self-motion off) and with the force-aware kernel law, beside the static limits
along the contact normal (`kernel_drake.experiments.contact_limit`); prints one line per trial and
the result of each search."""

import argparse
from pathlib import Path

from kernel_drake.experiments.contact_limit import DEFAULT_SETTINGS, PressTrialSettings, press_limit

SCENARIO = Path(__file__).resolve().parent.parent / "diagrams" / "contact_press_arm8.yaml"
# Both with the tangential relief (task.tangential_relief_m_per_s_per_N): without it the force-aware law's
# self-motion at the tip that friction holds builds a tangential load that saturates joint4 (197.8 N held).
RELIEF = "task.tangential_relief_m_per_s_per_N=1e-4"
METHODS = {"fixed posture": ["kernel.rate_rad_per_s=[0.0, 0.0]", RELIEF],
           "force-aware law": ["kernel.law=force_aware", RELIEF]}  # fmt: skip


def run(*, scenario=SCENARIO, settings=DEFAULT_SETTINGS) -> dict:
    """Both searches on `scenario`; returns {method: press_limit's result}."""
    results = {}
    for method, overrides in METHODS.items():
        print(f"{method}:", flush=True)
        r = results[method] = press_limit(scenario, settings, overrides)
        print(f"{method}: held {r['held_N']:.1f} N (bracket {r['bracket_N']}), static at q0 {r['at_q0_N']:.1f} N, "
              f"best on the self-motion {r['best_N']:.1f} N, ascent from q0 {r['climb_N']:.1f} N; {r['stop_reason']}",
              flush=True)  # fmt: skip
    return results


def main() -> None:
    """Parse the arguments and run."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--scenario", type=Path, default=SCENARIO)
    parser.add_argument("--steps", type=int, default=PressTrialSettings.steps, help="trials per search at most")
    parser.add_argument("--ramp", type=float, default=PressTrialSettings.ramp_s, help="the ramp to the peak (s)")
    args = parser.parse_args()
    run(scenario=args.scenario, settings=PressTrialSettings(steps=args.steps, ramp_s=args.ramp))


if __name__ == "__main__":
    main()
