"""The sensibility of an arm at a configuration, as text (`kernel-drake kernel`): A, L, the
eigenvalues of their Gram matrices, the singular values of [L; A], the four fibrations and the
kernel direction of system (3) (paper, section 2 and eq. 3)."""

from __future__ import annotations

import numpy as np

from kernel_drake.kinematics.sensibility import SingularConfigurationError, sensibility
from kernel_drake.robot.arm import PAPER_START_Q_RAD, load_arm
from kernel_drake.robot.model_file import ArmModelError


class ConfigurationSizeError(ArmModelError):
    """A configuration without one angle per joint of the arm."""


def describe_sensibility(*, model=None, q=None, independent=None, tool_frame: str = "tool") -> str:
    """The sensibility of the arm in `model` (default: the paper's 7-DOF arm) at q (rad; default:
    the paper's start on the paper's arm, zeros on another), with the independent joints named
    in `independent` (default: the last n − 6)."""
    arm = load_arm(model, tool_frame=tool_frame)
    default = PAPER_START_Q_RAD if model is None else np.zeros(arm.n)
    q = np.asarray(default if q is None else q, float)
    if q.size != arm.n:
        raise ConfigurationSizeError(f"q: expected {arm.n} joint angles, got {q.size}")
    independent = list(range(6, arm.n)) if independent is None else [arm.joint_index(name) for name in independent]
    s = sensibility(arm, q)
    with np.printoptions(precision=4, suppress=True, linewidth=110):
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
            f"SF_0 = {s.sf0.shape[1]}, SF_p0 = {s.sf_p0.shape[1]}, SF_r0 = {s.sf_r0.shape[1]}, "
            f"SF_pr = {s.sf_pr.shape[1]}"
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
