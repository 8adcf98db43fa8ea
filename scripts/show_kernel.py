"""Print the sensibility of an arm at a configuration: A, L, the kernel of system (3) and the
four fibrations (paper, section 2 and eq. 3)."""

import argparse
import sys

import numpy as np

from kernel_drake.arm import PAPER_START_Q_RAD, ArmModelError, load_arm
from kernel_drake.sensibility import SingularConfigurationError, sensibility


def run(*, model=None, q=None, independent=None, tool_frame="tool") -> str:
    arm = load_arm(model, tool_frame=tool_frame)
    q = np.asarray(PAPER_START_Q_RAD if q is None and model is None else (q if q is not None else np.zeros(arm.n)), float)
    if q.size != arm.n:
        raise ValueError(f"--q: expected {arm.n} joint angles, got {q.size}")
    independent = list(range(6, arm.n)) if independent is None else [arm.joint_index(name) for name in independent]
    s = sensibility(arm, q)
    np.set_printoptions(precision=4, suppress=True, linewidth=110)
    lines = [
        f"arm: {arm.model_path.name} ({arm.n} joints: {', '.join(arm.joint_names)})",
        f"q (rad): {q}",
        f"tool position in W (m): {arm.tool_pose(q).translation()}",
        f"A (3x{arm.n}, m/rad):\n{s.A}",
        f"L (3x{arm.n}, rad/rad):\n{s.L}",
        f"eigenvalues of A^T A: {s.eig_A.values}",
        f"eigenvalues of L^T L: {s.eig_L.values}",
        f"singular values of [L; A]: {s.jacobian_singular_values}",
        "fibration dimensions: "
        f"SF_0 = {s.sf0.shape[1]}, SF_p0 = {s.sf_p0.shape[1]}, SF_r0 = {s.sf_r0.shape[1]}, SF_pr = {s.sf_pr.shape[1]}"
        + ("  (singular configuration: the kernel is larger than n - 6)" if s.is_singular else ""),
    ]
    try:
        D = s.kernel_direction(independent)
        names = ", ".join(arm.joint_names[i] for i in independent)
        lines.append(f"kernel direction (independent {names} at unit rate):\n{D.T}")
        lines.append(f"|A k| = {np.linalg.norm(s.A @ D):.2e} m, |L k| = {np.linalg.norm(s.L @ D):.2e} rad")
    except SingularConfigurationError as error:
        lines.append(f"kernel direction: none ({error})")
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--model", help="URDF/SDFormat of the arm (default: the paper's 7-DOF arm)")
    parser.add_argument("--q", type=float, nargs="+", help="configuration, rad (default: the paper's start)")
    parser.add_argument("--independent", nargs="+", help="independent joint names (default: the last n - 6 joints)")
    args = parser.parse_args(argv)
    try:
        print(run(model=args.model, q=args.q, independent=args.independent))
    except (ArmModelError, ValueError) as error:
        print(f"show_kernel: {error}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
