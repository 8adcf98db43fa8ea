"""The conventional method, in the same diagram and servo as the paper's: pseudo-inverse
redundancy resolution with a null-space self-motion and task-space feedback.

Every control step T (the servo's period), at the configuration q_f (the desired one, or with
`feedback="measured"` the measured one — closed-loop differential inverse kinematics, the
setting where Drake users have seen redundant joints oscillate, Drake issue 9773):

    q̇_d = −K_task·J⁺(q_f)·e(q_f) + (I − J⁺J)(q_f)·q̇₀,       q_d ← q_d + T·q̇_d,

with e the tool pose error against the reference (`kernel_drake.manifold.pose_error_vector`),
J⁺ = Jᵀ(J Jᵀ)⁻¹ and q̇₀ driving the independent joints, scaled so that after the projection
they move at the same rates ω as the kernel law. (I − J⁺J) is the orthogonal projector on
SF_0 = Ker A ∩ Ker L, so the self-motion term is exactly the paper's kernel direction D·ω: the
two methods differ by the task-space feedback term, which costs a pseudo-inverse every step and
removes the drift the open-loop kernel law accumulates.

Outputs match `KernelTrajectorySource` (so the diagram logs them the same way): `x_desired`,
`a_desired` (zero), `kernel_direction` (the projected q̇₀/ω), and `anchor`, where every control
step counts as an anchor (it re-linearizes).
"""

import numpy as np

from kernel_drake.kernel_source import COUNT, HELD_SINGULAR, MOVING, STATUS, T_ANCHOR, AnchoredTrajectorySource
from kernel_drake.manifold import pose_error_vector
from kernel_drake.sensibility import jacobian, jacobian_metrics


class PseudoInverseNullSpaceSource(AnchoredTrajectorySource):
    """Input `q_measured` (n, rad; read with feedback="measured"); outputs as
    KernelTrajectorySource: `x_desired` (2n), `a_desired` (n), `kernel_direction` (n·m),
    `anchor` (2n + 6: q at the last step, q̇_d, t, step count, status, inf, σ_min, dim SF_0)."""

    def __init__(self, arm, *, q0, independent, rate_rad_per_s, period_s: float, task_gain_per_s: float,
                 feedback: str = "desired", X_ref=None, min_singular_value: float = 0.0):
        super().__init__()
        self._set_kernel_law(arm, independent, rate_rad_per_s, min_singular_value)
        self._period_s = period_s
        self._K = task_gain_per_s
        self._measured = feedback == "measured"
        self._X_ref = X_ref if X_ref is not None else arm.tool_pose(q0)
        q0 = np.asarray(q0, float)
        qdot, D, metrics, status = self._rates(q0)
        self._declare_anchor_ports(self._anchor_vector(q0, qdot, 0.0, 1, status, metrics), D)
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=period_s, offset_sec=0.0, update=self._step)

    def _anchor_vector(self, q, qdot, t, count, status, metrics):
        # t_stop = inf: the step's q̇_d holds until the next step.
        return np.concatenate([q, qdot, [t, count, status, np.inf, *metrics]])

    def _rates(self, q_f):
        """(q̇_d, D, (σ_min, dim SF_0), status) at the feedback configuration q_f."""
        J = jacobian(self._arm, q_f)
        metrics = jacobian_metrics(J)
        if metrics[0] < self._min_sigma or metrics[1] != self._n - 6:
            return np.zeros(self._n), np.zeros((self._n, self._m)), metrics, HELD_SINGULAR
        JJt_inv_J = np.linalg.solve(J @ J.T, J)  # (J Jᵀ)⁻¹ J
        N = np.eye(self._n) - J.T @ JJt_inv_J  # I − J⁺J
        NI = N[:, self._independent]
        D = NI @ np.linalg.inv(NI[self._independent])  # projected drive with D[independent] = I
        e = pose_error_vector(self._X_ref, self._arm.tool_pose(q_f))
        return -self._K * (JJt_inv_J.T @ e) + D @ self._omega, D, metrics, MOVING

    def _step(self, context, discrete_state):
        n = self._n
        _, a, D_held = self._unpack(context)
        t = context.get_time()
        if a[STATUS] != MOVING or t <= a[T_ANCHOR]:
            return
        q_d, _ = self.desired(context)
        q_f = np.array(self._q_port.Eval(context)) if self._measured else q_d
        qdot, D, metrics, status = self._rates(q_f)
        if status != MOVING:
            qdot, D = np.zeros(n), D_held
        discrete_state.set_value(self._anchor, self._anchor_vector(q_d, qdot, t, a[COUNT] + 1, status, metrics))
        discrete_state.set_value(self._D, D.ravel(order="F"))

