"""Do online anchors make the redundant joints oscillate? (Drake issue 9773 saw it with closed-loop
differential IK.) Runs measured and projected anchors every N servo samples under a 9 s push
from the left and plots the tracking error of the redundant joints; writes
online_stability.png and online_stability.json into --out (default out/online_stability/).
"""

import argparse
import sys
from pathlib import Path

import numpy as np

from kernel_drake.cli import run_guarded
from kernel_drake.diagram import simulate
from kernel_drake.results import write_atomically, write_json
from kernel_drake.scenario import loads_scenario

SAMPLES = (1, 3, 10, 100, 1000)
SCENARIO = """duration_s: {duration}
log_period_s: 0.01
kernel: {{rate_rad_per_s: [-0.1], period_s: {period}, anchor: {anchor}}}
pushes: [{{direction: left, peak_N: 10.0, start_s: 0.5, rise_s: 0.3, hold_s: 9.0, fall_s: 0.0}}]
"""


def run(*, out_dir, duration_s: float = 10.0, log=print) -> dict:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    fig, axes = plt.subplots(2, 1, figsize=(8.5, 6.5), sharex=True)
    table = []
    for ax, anchor in zip(axes, ("measured", "projected")):
        for i, samples in enumerate(SAMPLES):
            result = simulate(loads_scenario(SCENARIO.format(duration=duration_s, period=samples * 0.001, anchor=anchor)))
            e = result.tracking_error_rad
            ax.plot(result.t_s, e[:, 6] * 1e3, color=f"C{i}", label=f"q7, every {samples} samples")
            ax.plot(result.t_s, e[:, 4] * 1e3, color=f"C{i}", ls=":", lw=0.8)
            row = {"anchor": anchor, "every_samples": samples,
                   "oscillation_early_rad": result.oscillation_rad(2.0, 0.5 * duration_s),
                   "oscillation_late_rad": result.oscillation_rad(0.65 * duration_s, 0.95 * duration_s),
                   "max_abs_tracking_error_rad": float(np.abs(e).max())}
            table.append(row)
            log(f"{anchor:9s} every {samples:4d} samples: oscillation {row['oscillation_early_rad']:.2e} -> "
                f"{row['oscillation_late_rad']:.2e} rad, max |q - q_d| {row['max_abs_tracking_error_rad']:.2e} rad")
        ax.set_title(f"{anchor} anchors: tracking error q − q_d under a 10 N push from the left (q7 solid, q5 dotted)",
                     fontsize=9)
        ax.set_ylabel("q − q_d [mrad]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=3)
    axes[-1].set_xlabel("time [s]")
    fig.tight_layout()
    write_atomically(out / "online_stability.png", lambda p: fig.savefig(p, format="png", dpi=110))
    plt.close(fig)
    result = {"rows": table, "grows": [r for r in table if r["oscillation_late_rad"] > 1.25 * r["oscillation_early_rad"] + 2e-5]}
    write_json(out / "online_stability.json", result)
    log(f"wrote {out}/online_stability.png, {out}/online_stability.json; growing: {len(result['grows'])}")
    return result


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", default="out/online_stability")
    parser.add_argument("--duration", type=float, default=10.0)
    args = parser.parse_args(argv)
    return run_guarded("online_stability", lambda: run(out_dir=args.out, duration_s=args.duration) and 0)


if __name__ == "__main__":
    sys.exit(main())
