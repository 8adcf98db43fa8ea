"""The conventional answers to a force task, in place of the paper's servo: a Cartesian torque law.

`task.method` chooses who presses (`kernel_drake.systems.force_task`): `kernel` (the paper's method:
the servo with corrections holds the source's joint trajectory, the force loop feeds SF_p0), or one
of the two conventional controllers here, which replace the joint servo by a task-space torque law
at the tool point T, sampled at `servo.period_s` (zero-order hold), on the same sensor, the same
drives and encoders (the hardware profile) and the same model of the arm (gravity, kinematics):

    τ = g(q) + Jᵀ·(−K·e − D·(ẋ − ẋ_s) + a_W·F_c) + (I − Jᵀ J⁺ᵀ)·(K_n·(q_s − q) − D_n·(q̇ − q̇_s))

* e = [rotation vector of R_WT·R_WSᵀ; p_T − p_S] (W), the tool's pose from the set-point X_S =
  X_WT(q_s), q_s the source's joint set-point (the start posture, fed along a_W until contact and
  along the slide path; the kernel self-motion does not run); J the 6×n tool Jacobian [ω; v] in W;
  ẋ − ẋ_s = J·(q̇ − q̇_s);
* K = diag(K_r I₃, K_t I₃); D = 2ζ·(K^½ Λ₀ K^½)^½, Λ₀ = (J M⁻¹ Jᵀ)⁻¹ the operational-space inertia
  at the start, so ζ is the damping ratio of the Cartesian spring on the arm's own inertia;
* the null-space posture term (the franka_ros `cartesian_impedance_example_controller` pattern):
  a joint spring K_n to q_s with damping D_n = 2ζ·√(K_n·Ī) (Ī the servo's inertia), projected by
  I − Jᵀ J⁺ᵀ so that it exerts no force at the tool;
* the force along the surface normal a_W (the tool's approach axis), from the contact instant t_c
  until the force is lost (the source's `task` output: t_c, F_d, the loss instant), F_n the sensed
  normal force (the reading less the task's tare): F_c = F_d + K_pf·(F_d − F_n) + K_if·∫(F_d − F_n) dt, at least 0 (the tool only pushes).

The two methods are the law with different gains (`CartesianControlConfig`, one set per method):

* ``impedance``: a soft Cartesian spring with the force feedforward and its integral term (the
  franka_ros example pair: `cartesian_impedance_example_controller` with the integral of
  `force_example_controller`), K_pf = 0;
* ``parallel``: parallel force/position control (Chiaverini & Sciavicco 1993): a stiff position PD
  in all directions and a PI force loop along the normal, whose integral makes the force prevail
  over the position along the constrained direction. In the Jᵀ form, without the paper's inverse
  dynamics: the redundancy's null space gets the posture term above.

Outputs as the servo's: `tau` (n, N·m, clipped at the effort limits), `saturated` (n, 0/1) and `z`
(2n, zeros: no corrections); its inputs are the servo's plus `task` (9: t_c, F_d, the loss instant,
the sensor's tare in S; `kernel_drake.systems.force_task`) and, with the task's
`known_push`, `push_W` (3, N, W: the prescribed push, taken out of the sensed normal force).
"""

import numpy as np
import scipy.linalg
from pydrake.math import RotationMatrix
from pydrake.systems.framework import LeafSystem

from kernel_drake.kinematics.force_aware import tool_wrench_W
from kernel_drake.kinematics.sensibility import jacobian
from kernel_drake.systems.contact_control_config import METHODS as METHODS
from kernel_drake.systems.contact_control_config import CartesianControlConfig
from kernel_drake.systems.servo import servo_inertia


def rotation_vector(R) -> np.ndarray:
    """θ·k (rad) of a rotation matrix R (the angle-axis of R, in R's frame of expression)."""
    angle_axis = RotationMatrix(R).ToAngleAxis()
    return angle_axis.angle() * angle_axis.axis()


class CartesianForceController(LeafSystem):
    """The Cartesian torque law of the module docstring, sampled every `period_s`: discrete state
    [τ (n), ∫(F_d − F_n) dt (1)]; inputs `x_measured` (2n), `x_desired` (2n), `a_desired` (n,
    unused: the law has no joint acceleration feedforward), `wrench_sensor` (6, S), `task` (9), with a
    known push `push_W` (3, W)."""

    def __init__(self, arm, gains: CartesianControlConfig, *, q0, axis_W, period_s: float, known_push: bool = False):
        super().__init__()
        n = self.n = arm.n
        self._arm, self._gains, self._period = arm, gains, period_s
        self._axis_W = np.asarray(axis_W, float)
        self._K = np.diag([gains.rotational_stiffness_Nm_per_rad] * 3 + [gains.stiffness_N_per_m] * 3)
        self._x_port = self.DeclareVectorInputPort("x_measured", 2 * n)
        self._xd_port = self.DeclareVectorInputPort("x_desired", 2 * n)
        self.DeclareVectorInputPort("a_desired", n)
        self._wrench_port = self.DeclareVectorInputPort("wrench_sensor", 6)
        self._task_port = self.DeclareVectorInputPort("task", 9)
        self._push_port = self.DeclareVectorInputPort("push_W", 3) if known_push else None
        self._state = self.DeclareDiscreteState(n + 1)
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=period_s, offset_sec=0.0, update=self._update)
        self.DeclareVectorOutputPort("tau", n, self._calc_tau, prerequisites_of_calc={self.xd_ticket()})
        self.DeclareVectorOutputPort("saturated", n, self._calc_saturated, prerequisites_of_calc={self.xd_ticket()})
        self.DeclareVectorOutputPort("z", 2 * n, lambda context, output: output.SetZero(),
                                     prerequisites_of_calc={self.nothing_ticket()})  # fmt: skip
        self._D, self._D_n = self._damping(q0)

    def _damping(self, q0) -> tuple[np.ndarray, np.ndarray]:
        """(D 6×6, D_n n) from the model's inertia at the start q0 (module docstring)."""
        plant, context = self._arm.plant, self._arm.context
        plant.SetPositions(context, q0)
        M = plant.CalcMassMatrix(context)
        J = jacobian(self._arm, q0)
        Lambda = np.linalg.inv(J @ np.linalg.solve(M, J.T))
        root_K = np.sqrt(self._K)
        zeta = self._gains.damping_ratio
        D = 2 * zeta * np.real(scipy.linalg.sqrtm(root_K @ Lambda @ root_K))
        D_n = 2 * zeta * np.sqrt(self._gains.null_space_stiffness_Nm_per_rad * servo_inertia(M))
        return 0.5 * (D + D.T), D_n

    def law(self, context, integral: float) -> tuple[np.ndarray, float]:
        """(τ before the clip, the integral after this sample) at the context's inputs."""
        arm, g, n = self._arm, self._gains, self.n
        x, x_s = self._x_port.Eval(context), self._xd_port.Eval(context)
        q, v, q_s, v_s = x[:n], x[n:], x_s[:n], x_s[n:]
        X_S = arm.tool_pose(q_s)
        X_T = arm.tool_pose(q)
        e = np.concatenate([rotation_vector(X_T.rotation().matrix() @ X_S.rotation().matrix().T),
                            X_T.translation() - X_S.translation()])  # fmt: skip
        J = jacobian(arm, q)
        wrench = -self._K @ e - self._D @ (J @ (v - v_s))
        task = self._task_port.Eval(context)
        t_c, F_d, t_lost = task[:3]
        if t_c >= 0 and t_lost < 0:  # the reading less the task's tare (task[3:])
            F_n = -float(self._axis_W @ tool_wrench_W(arm, q, self._wrench_port.Eval(context) - task[3:])[3:])
            if self._push_port is not None:  # the task's known push (kernel_drake.systems.force_task)
                F_n += float(self._axis_W @ self._push_port.Eval(context))
            integral += (F_d - F_n) * self._period
            F_c = F_d + g.force_proportional_gain * (F_d - F_n) + g.force_integral_gain_per_s * integral
            wrench[3:] += self._axis_W * max(F_c, 0.0)
        null = np.eye(n) - J.T @ np.linalg.pinv(J.T)
        posture = g.null_space_stiffness_Nm_per_rad * (q_s - q) - self._D_n * (v - v_s)
        return arm.gravity_torque_Nm(q) + J.T @ wrench + null @ posture, integral

    def _update(self, context, discrete_state) -> None:
        state = context.get_discrete_state(self._state).get_value()
        tau, integral = self.law(context, float(state[-1]))
        discrete_state.set_value(self._state, np.concatenate([tau, [integral]]))

    def latch(self, context) -> None:
        """Start the held torque from the law at `context` (this system's, in a root context), as
        the sample at t = 0 will."""
        tau, _ = self.law(context, 0.0)
        context.SetDiscreteState(self._state, np.concatenate([tau, [0.0]]))

    def _limits(self) -> np.ndarray:
        return self._arm.effort_limit_Nm

    def _calc_tau(self, context, output) -> None:
        tau = context.get_discrete_state(self._state).get_value()[: self.n]
        limit = self._limits()
        output.SetFromVector(np.clip(tau, -limit, limit))

    def _calc_saturated(self, context, output) -> None:
        tau = context.get_discrete_state(self._state).get_value()[: self.n]
        output.SetFromVector((np.abs(tau) > self._limits()).astype(float))
