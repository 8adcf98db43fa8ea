"""The conventional method, in the same diagram and servo as the paper's: pseudo-inverse
redundancy resolution with a null-space self-motion and task-space feedback.

Every control step T (the servo's period), at the configuration q_f (the desired one, or with
`feedback="measured"` the measured one — closed-loop differential inverse kinematics, the
setting where Drake users have seen redundant joints oscillate, Drake issue 9773):

    q̇_d = −K_task·J⁺(q_f)·e(q_f) + (I − J⁺J)(q_f)·q̇₀,       q_d ← q_d + T·q̇_d,

with e the tool pose error against the reference (`kernel_drake.kinematics.pose.error_vector_W`),
J⁺ = Jᵀ(J Jᵀ)⁻¹ and q̇₀ driving the independent joints, scaled so that after the projection
they move at the same rates ω as the kernel law. (I − J⁺J) is the orthogonal projector on
SF_0 = Ker A ∩ Ker L, so the self-motion term is exactly the paper's kernel direction D·ω: the
two methods differ by the task-space feedback term, which costs a pseudo-inverse every step and
removes the drift the open-loop kernel law accumulates.

Ports, states and the update event are `AnchoredTrajectorySource`'s (so the diagram logs both
sources the same way): `kernel_direction` is the projected q̇₀/ω, and every control step counts
as an anchor (it re-linearizes), written by the same anchor update as the kernel source's; the
hold rule at a step is the kernel law's Jacobian rule (`LinearKernelLaw.jacobian_hold`).
"""

import math

import numpy as np

from kernel_drake.kinematics.kernel_law import Anchor, HoldReason, LinearKernelLaw
from kernel_drake.kinematics.pose import error_vector_W
from kernel_drake.kinematics.sensibility import SingularConfigurationError, jacobian
from kernel_drake.systems.kernel_source import AnchoredTrajectorySource

# The independent joints' block N_II of the null-space projector (I − J⁺J, eigenvalues 0 and 1) is
# inverted to drive them at ω; below this smallest singular value σ they barely move along the
# kernel (they cannot parametrise it: |D| is bounded only by 1/√σ), and the self-motion holds (SINGULAR).
MIN_DRIVE_SINGULAR_VALUE = 1e-6


class PseudoInverseNullSpaceSource(AnchoredTrajectorySource):
    """The conventional method; ports of `AnchoredTrajectorySource` (`q_measured` is read with
    feedback="measured"). Its anchor is the desired configuration at the last step, its rate q̇_d
    the step's, held until the next step (t_stop = inf)."""

    def __init__(
        self,
        law: LinearKernelLaw,
        *,
        q0,
        period_s: float,
        task_gain_per_s: float,
        feedback: str = "desired",
        X_ref=None,
    ):
        """`law`: the self-motion's law (its Jacobian hold rule applies at every step); `period_s`:
        the control step; `task_gain_per_s`: K_task; `feedback`: pose error of the desired or the
        measured configuration; `X_ref`: the reference tool pose (default: at q0)."""
        arm = law.arm
        self._arm, self._law = arm, law
        self._K = task_gain_per_s
        self._measured = feedback == "measured"
        self._X_ref = X_ref if X_ref is not None else arm.tool_pose(q0)
        q0 = np.asarray(q0, float)
        qdot, D, metrics, status = self._rates(q0)
        if status == HoldReason.SINGULAR and law.jacobian_hold(jacobian(arm, q0))[0] == HoldReason.MOVING:
            names = ", ".join(arm.joint_names[j] for j in law.independent)
            raise SingularConfigurationError(
                f"the independent joints (kernel.independent_joints: {names}) cannot parametrise the kernel "
                "at this start configuration (they barely move along it): choose others, or another start"
            )
        super().__init__(self._law, Anchor(q0, qdot, 0.0, 1, status, math.inf, *metrics), D, update_period_s=period_s)

    def _rates(self, q_f, t_s: float = 0.0):
        """(q̇_d, D, (σ_min, dim SF_0), status) at the feedback configuration q_f; held (SINGULAR)
        where J Jᵀ or the independent joints' block N_II cannot be inverted."""
        law, n = self._law, self._law.n
        J = jacobian(self._arm, q_f)
        status, metrics = law.jacobian_hold(J)
        if status == HoldReason.MOVING:
            try:
                JJt_inv_J = np.linalg.solve(J @ J.T, J)  # (J Jᵀ)⁻¹ J
                D = _drive(np.eye(n) - J.T @ JJt_inv_J, law.independent)  # I − J⁺J
            except np.linalg.LinAlgError:
                D = None
            if D is not None:
                X_ref, twist_W = self._task(t_s)
                e = error_vector_W(X_ref, self._arm.tool_pose(q_f))
                task = -self._K * (JJt_inv_J.T @ e) if twist_W is None else JJt_inv_J.T @ (twist_W - self._K * e)
                return task + D @ law.omega, D, metrics, HoldReason.MOVING
            status = HoldReason.SINGULAR
        return np.zeros(n), np.zeros((n, law.m)), metrics, status

    def _task(self, t_s: float):
        """(the reference tool pose, the commanded tool twist [ω; v] in W or None) of the step that
        starts at t_s (s): here the fixed X_ref and none (a drill's feed moves both)."""
        return self._X_ref, None

    def _next_anchor(self, context):
        a = self.anchor(context)
        t = context.get_time()
        if a.status != HoldReason.MOVING or t <= a.t_s:
            return None
        q_d, _ = self.desired(context)
        q_f = np.array(self._q_port.Eval(context)) if self._measured else q_d
        qdot, D, metrics, status = self._rates(q_f, t)
        if status != HoldReason.MOVING:
            qdot, D = np.zeros(self._n), self.direction(context)
        return Anchor(q_d, qdot, t, a.count + 1, status, math.inf, *metrics), D


def _drive(N: np.ndarray, independent) -> np.ndarray | None:
    """The projected drive D = N_I·N_II⁻¹ (D[independent] = I), or None where N_II is (nearly) singular."""
    NI = N[:, independent]
    block = NI[independent]
    if not np.linalg.svd(block, compute_uv=False)[-1] >= MIN_DRIVE_SINGULAR_VALUE:  # (a NaN fails it too)
        return None
    return NI @ np.linalg.inv(block)
