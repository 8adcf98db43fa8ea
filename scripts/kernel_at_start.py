"""The sensibility of a scenario's arm at its start configuration: the position homomorphism A
(m/rad), the orientation homomorphism L (rad/rad) and the kernel direction k of system (3), the
joint motion that keeps the tool's pose (one per independent joint), checked by |J k| with
J = [L; A]. Writes them to <name>_kernel.json."""

import argparse
from pathlib import Path

import numpy as np

from kernel_drake.data import scenario_file
from kernel_drake.kinematics.sensibility import sensibility
from kernel_drake.outputs import write_json
from kernel_drake.robot.arm import load_arm
from kernel_drake.sim.scenario import load_scenario


def run(*, scenario, out: Path) -> dict:
    """A, L, k and |J k| at the scenario's q0; returns them as a dict (also written as JSON)."""
    arm = load_arm(**scenario.arm.model_arguments())
    q0 = scenario.arm.start(arm)
    independent = scenario.kernel.independent_indices(arm)
    s = sensibility(arm, q0)
    D = s.kernel_direction(independent)  # n x (n - 6): one column per independent joint at 1 rad/s
    residual = float(np.linalg.norm(s.jacobian @ D))
    with np.printoptions(precision=4, suppress=True, linewidth=100):
        print(f"{arm.model_path.name}, q0 = {q0} rad")
        print(f"A (m/rad):\n{s.A}\nL (rad/rad):\n{s.L}")
        print(f"kernel direction k ({', '.join(scenario.kernel.independent_joints)} at 1 rad/s):\n{D.T}")
    print(f"|J k| = {residual:.2e} (kernel dimension {s.dim_sf0}, sigma_min {s.sigma_min:.3f})")
    result = {"joints": list(arm.joint_names), "q0_rad": q0.tolist(), "A": s.A.tolist(), "L": s.L.tolist(),
              "kernel_directions": D.T.tolist(), "J_k_norm": residual}  # fmt: skip
    print(f"wrote {write_json(out / f'{scenario.name}_kernel.json', result)}")
    return result


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("scenario", nargs="?", default="paper_frontal_push", help="a shipped name or a YAML file")
    parser.add_argument("--out", type=Path, default=Path("out/examples"), help="output folder")
    args = parser.parse_args()
    run(scenario=load_scenario(scenario_file(args.scenario)), out=args.out)


if __name__ == "__main__":
    main()
