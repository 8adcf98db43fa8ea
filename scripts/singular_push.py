"""Run a scenario that heads for a singular configuration (default diagrams/singular_push.yaml)
and plot what happens: the Jacobian's smallest singular value and the kernel dimension at each
anchor, the joints, the desired joint rates against their limits, torque saturation, the
push and the orientation error. Writes singular_push.png and summary.json into --out.
"""

import argparse
import sys
from pathlib import Path

import numpy as np

from kernel_drake.cli import run_guarded
from kernel_drake.diagram import build_diagram, run_built
from kernel_drake.results import write_atomically, write_json
from kernel_drake.scenario import load_scenario

DEFAULT = Path(__file__).resolve().parent.parent / "diagrams" / "singular_push.yaml"


def run(*, scenario_path=DEFAULT, out_dir="out/singular_push", log=print) -> dict:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    scenario = load_scenario(scenario_path)
    diagram, handles = build_diagram(scenario, source=str(scenario_path))
    result = run_built(scenario, diagram, handles)
    summary = result.summary()
    k = summary["kernel"]
    t = result.t_s
    fig, axes = plt.subplots(4, 1, figsize=(8.5, 9.0), sharex=True)
    held = k["held_from_s"]
    axes[0].plot(t, result.sigma_min, label="σ_min of [L; A] at the anchor")
    axes[0].axhline(scenario.kernel.min_singular_value, color="k", ls=":", label="kernel.min_singular_value")
    axes[0].set_ylabel("σ_min")
    ax_dim = axes[0].twinx()
    ax_dim.step(t, result.kernel_dimension, "C3", where="post", lw=0.8)
    ax_dim.set_ylabel("dim SF_0", color="C3")
    for j in range(handles.arm.n):
        axes[1].plot(t, result.q_rad[:, j] - result.q_rad[0, j], label=f"q{j + 1}")
    axes[1].set_ylabel("q − q(0) [rad]")
    limits = handles.arm.v_limit_rad_per_s
    for j in (3, 5):
        axes[2].plot(t, np.abs(result.v_d_rad_per_s[:, j]) / limits[j], label=f"|q̇{j + 1}_d| / limit")
    axes[2].plot(t, result.saturated.max(axis=1), "k", lw=0.8, label="a torque saturated (1 = yes)")
    axes[2].set_ylabel("fraction of limit")
    axes[3].plot(t, result.orientation_error_rad["measured"], label="measured orientation error [rad]")
    ax_push = axes[3].twinx()
    ax_push.plot(t, np.linalg.norm(result.push_W_N, axis=1), "k:", lw=1)
    ax_push.set_ylabel("push [N]")
    axes[3].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper left")
        if held is not None:
            ax.axvline(held, color="C3", lw=1)
    fig.suptitle(f"{scenario.name}: {k['status']}" + (f" at t = {held:.3f} s" if held is not None else ""), fontsize=10)
    fig.tight_layout()
    out = Path(out_dir)
    write_atomically(out / "singular_push.png", lambda p: fig.savefig(p, format="png", dpi=110))
    plt.close(fig)
    write_json(out / "summary.json", summary)
    log(f"{scenario.name}: {k['status']}" + (f" from t = {held:.3f} s" if held is not None else "") +
        f"; smallest σ_min {k['min_singular_value']:.4f}, kernel dimensions {k['kernel_dimensions']}, "
        f"torque saturated: {summary['torque_Nm']['saturated']}; wrote {out}/singular_push.png")
    return summary


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("scenario", nargs="?", default=str(DEFAULT))
    parser.add_argument("--out", default="out/singular_push")
    args = parser.parse_args(argv)
    return run_guarded("singular_push", lambda: run(scenario_path=args.scenario, out_dir=args.out) and 0)


if __name__ == "__main__":
    sys.exit(main())
