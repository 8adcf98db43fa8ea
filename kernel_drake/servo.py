"""ServoWithCorrections: the paper's servo control with standard corrections, eqs. (6)-(8).

The reading we implement (all vectors per joint, rad, s; Ī = diag of the mass matrix M(q0),
kg·m², rotor inertia included; Δq = q − q_d, Δq̇ = q̇ − q̇_d):

    τ = g(q) + N(q, F_ext) + Ī·[q̈_d − K2(Δq̇ − ż) − K1(Δq − z)]          (eq. 8, gains in Ī units)
    z̈ + K2 ż + K1 z = K·V(t_i),   V = M1 Δq + M2 Δq̇ + M3 Δq̈              (eq. 7)

**Why Ī.** Eq. (7) is an ODE in z, so K1 (1/s²) and K2 (1/s) are rates; eq. (8) uses the same
K1, K2 as torque gains (N·m/rad, N·m·s/rad). The units agree only if the torque gains are
normalised by an inertia: eq. (6) is a computed-torque law, τ = A(q)[...] + B, whose error
e = Δq − z obeys ë + K2 ė + K1 e = 0. We take A ≈ Ī, constant and diagonal (the paper's eq. 8
drops the coupling and the Coriolis terms), so K1 = ω², K2 = 2ζω are a per-joint bandwidth ω
and damping ζ (`servo.bandwidth_rad_per_s`, `servo.damping_ratio`), the same in both equations,
and the stiffness of joint j is Ī_j·ω². The z̈ term of eq. (6) is left out, as in eq. (8).

**Corrections.** K (dimensionless) and M1 (1/s²), M2 (1/s), M3 (–) are scalars for all joints.
With the paper's sign of V (q − q_d), K < 0 makes the corrections act against the error: at
steady state z = K·M1/(K1 − K·M1)·Δq and the static stiffness grows by (K1 − K M1)/K1 (×2 for
the defaults K = −1, M1 = K1). The correction dynamics, s²(1 − K M3) + s(K2 − K M2) + (K1 − K M1),
must be stable: `kernel_drake.scenario.validate` rejects gains that are not.

**Sampling.** With `period_s` > 0 the servo is a digital controller: every period it samples
its inputs, computes τ (held, zero-order) and V (held over [t_i, t_i+1], as eq. 7 is written),
and Δq̈ is the backward difference of the sampled Δq̇; between samples z follows eq. (7) with
the held forcing [0; K·V] in a C++ LinearSystem (`corrections_integrator`: its state is [z, ż],
read back through the servo's `z` input), so no Python runs at the integrator's evaluations.
With `period_s` = 0 it is continuous (τ and V computed from the inputs at every evaluation; M3
must be 0; [z, ż] its own continuous state), for `Linearize`.

**Force feedforward.** N(q, F_ext) = −J_Fᵀ F_W, with F_W the measured wrench (sensor frame,
rotated to the world, about the sensor origin) and J_F the 6×n spatial Jacobian, in W, of
(`force_feedforward`):

* ``sensor_frame`` (default, the paper's eq. 8): the sensor frame S itself. S is fixed to the
  body between joints 6 and 7, so joint 7's column is zero: the push's torque about joint 7 is
  not fed forward and joint 7 deflects under it, as the paper observed.
* ``last_link``: the point of the last link at the sensor origin, taking the wrench to act on
  the last link; joint 7 is fed forward too and a push F on the tool gets −Jᵀ F.
* ``none``: N = 0.

**Null-space compliance** (`null_space_stiffness_ratio` r < 1, the way modern impedance
controllers treat the null space): the PD stiffness S1 = Ī·K1 becomes
K_s = S1 − (1 − r)·S1 D (Dᵀ S1 D)⁻¹ Dᵀ S1, with D any basis of SF_0 at the measured q (the
formula does not depend on which): stiffness r·S1 along SF_0 and S1 on what is S1-orthogonal to
it (symmetric, positive definite). `kernel_basis` provides D from the 6×n Jacobian (one Jacobian
per sample; default `kernel_drake.sensibility.kernel_svd`; the diagram passes the kernel law's
6×6 solve, cheaper). The damping S2 = Ī·K2 is treated alike with √r, keeping
the damping ratio. A push then deflects the arm mostly along the kernel, where the tool does
not move. r = 1 is the plain diagonal servo.

Torques saturate at the model's effort limits; `saturated` says which joints did (0/1).
"""

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.common.value import AbstractValue
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import ContinuousStateIndex, LeafSystem_, ValueProducer
from pydrake.systems.primitives import LinearSystem
from pydrake.systems.scalar_conversion import TemplateSystem

from kernel_drake.config import scenario_choice, scenario_error, scenario_number
from kernel_drake.sensibility import kernel_svd

FEEDFORWARD_FRAMES = ("sensor_frame", "last_link", "none")


@dataclass
class ServoConfig:
    """Servo control with standard corrections, eqs. (6)-(8); see `kernel_drake.servo`."""

    period_s: float = 0.001  # sample period of the servo; 0 = continuous-time servo
    bandwidth_rad_per_s: float = 40.0  # K1 = ω², K2 = 2ζω (1/s², 1/s)
    damping_ratio: float = 1.0
    correction_gain: float = -1.0  # K of eq. (7), dimensionless; 0 switches the corrections off
    m1_per_s2: float = 1600.0  # M1 of V = M1 Δq + M2 Δq̇ + M3 Δq̈
    m2_per_s: float = 80.0
    m3: float = 0.0
    gravity_compensation: bool = True
    # N(q, F_ext) of eq. (8) from the sensor, through the Jacobian of: sensor_frame (the paper;
    # joint 7, beyond the sensor, gets none), last_link (joint 7 too), or none.
    force_feedforward: str = "sensor_frame"
    # Stiffness (and damping, by its square root) along SF_0 relative to across it: 1 = uniform,
    # below 1 the servo yields along the kernel, where a deflection does not move the tool.
    null_space_stiffness_ratio: float = 1.0

    def validate(self, source: str) -> None:
        scenario_choice(source, "servo.force_feedforward", self.force_feedforward, FEEDFORWARD_FRAMES)
        scenario_number(source, "servo.period_s", self.period_s, non_negative=True)
        scenario_number(source, "servo.bandwidth_rad_per_s", self.bandwidth_rad_per_s, positive=True)
        scenario_number(source, "servo.damping_ratio", self.damping_ratio, positive=True)
        for name in ("correction_gain", "m1_per_s2", "m2_per_s", "m3"):
            scenario_number(source, f"servo.{name}", getattr(self, name))
        scenario_number(source, "servo.null_space_stiffness_ratio", self.null_space_stiffness_ratio, positive=True)
        if self.null_space_stiffness_ratio > 1:
            raise scenario_error(source, "servo.null_space_stiffness_ratio", "must be in (0, 1]")
        K1, K2 = self.bandwidth_rad_per_s**2, 2.0 * self.damping_ratio * self.bandwidth_rad_per_s
        K = self.correction_gain
        # The correction dynamics (eq. 7 with V fed back) is s²(1 − K M3) + s(K2 − K M2) + (K1 − K M1).
        for coef, what in (
            (1 - K * self.m3, "1 - K*M3"),
            (K2 - K * self.m2_per_s, "K2 - K*M2"),
            (K1 - K * self.m1_per_s2, "K1 - K*M1"),
        ):
            if coef <= 0:
                raise scenario_error(
                    source,
                    "servo.correction_gain",
                    f"unstable corrections: {what} = {coef:.4g} must be positive (K = {K}, eq. 7)",
                )
        if self.period_s > 0 and self.bandwidth_rad_per_s * self.period_s > 0.5:
            raise scenario_error(
                source,
                "servo.bandwidth_rad_per_s",
                f"bandwidth × period = "
                f"{self.bandwidth_rad_per_s * self.period_s:.3g} > 0.5: too fast for the sample rate",
            )
        if self.period_s == 0 and self.m3 != 0:
            raise scenario_error(
                source, "servo.m3", "a continuous-time servo (period_s = 0) has no sampled Δq̈; set m3 to 0"
            )


@dataclass(frozen=True)
class ServoGains:
    """Per-joint gains (arrays of n): K1 (1/s²), K2 (1/s), inertia Ī (kg·m²); scalars K, M1-M3."""

    K1: np.ndarray
    K2: np.ndarray
    inertia: np.ndarray
    K: float
    M1: float
    M2: float
    M3: float

    @staticmethod
    def from_config(arm, q0, config: ServoConfig) -> "ServoGains":
        """The gains of a scenario's `servo` section, by `from_rule` at the start q0 (rad)."""
        c = config
        return ServoGains.from_rule(
            arm, q0, bandwidth_rad_per_s=c.bandwidth_rad_per_s, damping_ratio=c.damping_ratio,
            correction_gain=c.correction_gain, m1_per_s2=c.m1_per_s2, m2_per_s=c.m2_per_s, m3=c.m3,
        )  # fmt: skip

    @staticmethod
    def from_rule(arm, q0, *, bandwidth_rad_per_s, damping_ratio, correction_gain, m1_per_s2, m2_per_s, m3):
        """K1 = ω², K2 = 2ζω for every joint; Ī = diag M(q0) of the plant (rotor inertia included)."""
        arm.plant.SetPositions(arm.context, q0)
        inertia = arm.plant.CalcMassMatrix(arm.context).diagonal().copy()
        n = arm.n
        return ServoGains(
            K1=np.full(n, bandwidth_rad_per_s**2),
            K2=np.full(n, 2.0 * damping_ratio * bandwidth_rad_per_s),
            inertia=inertia,
            K=correction_gain,
            M1=m1_per_s2,
            M2=m2_per_s,
            M3=m3,
        )


@TemplateSystem.define("ServoWithCorrections_", T_list=[float, AutoDiffXd])
def ServoWithCorrections_(T):
    class Impl(LeafSystem_[T]):
        """Inputs `x_measured` (2n: q, q̇), `x_desired` (2n), `a_desired` (n), `wrench_sensor` (6:
        torque N·m, force N, sensor frame); outputs `tau` (n, N·m), `saturated` (n, 0/1).
        Continuous servo: continuous state [z, ż] and output `z` (2n: z rad, ż rad/s). Sampled:
        input `z` (2n) and output `forcing` (2n, eq. 7's [0; K·V], held), for
        `corrections_integrator`. Scalar-convertible to AutoDiffXd (for `Linearize` of the
        continuous-time servo)."""

        def _construct(
            self,
            arm,
            gains: ServoGains,
            *,
            period_s: float,
            gravity_compensation: bool = True,
            force_feedforward: str = "sensor_frame",
            null_space_stiffness_ratio: float = 1.0,
            kernel_basis: Callable[[np.ndarray], np.ndarray] | None = None,
            converter=None,
        ):
            LeafSystem_[T].__init__(self, converter)
            self._args = (
                arm,
                gains,
                dict(
                    period_s=period_s,
                    gravity_compensation=gravity_compensation,
                    force_feedforward=force_feedforward,
                    null_space_stiffness_ratio=null_space_stiffness_ratio,
                    kernel_basis=kernel_basis,
                ),
            )
            n = arm.n
            self._n = n
            plant = arm.plant if T is float else arm.plant.ToAutoDiffXd()
            self._plant = plant
            # Scratch for kinematics and dynamics; a copy of the arm's own context, whose parameters
            # may be the servo's perturbed model (kernel_drake.model_error; AutoDiffXd: the defaults).
            self._context = arm.context.Clone() if T is float else plant.CreateDefaultContext()
            self._take_frames(arm, plant, force_feedforward)
            self._g = gains
            self._period_s = period_s
            self._gravity = gravity_compensation
            self._feedforward = force_feedforward != "none" and arm.sensor_joint is not None
            self._feedforward_at_sensor = force_feedforward != "last_link"
            self._effort = arm.effort_limit_Nm
            self._none_saturated = np.zeros(n)
            self._ns_ratio = null_space_stiffness_ratio
            self._kernel_basis = kernel_basis if kernel_basis is not None else kernel_svd
            self._precompute(gains)

            self._x_port = self.DeclareVectorInputPort("x_measured", 2 * n)
            self._xd_port = self.DeclareVectorInputPort("x_desired", 2 * n)
            self._ad_port = self.DeclareVectorInputPort("a_desired", n)
            self._wrench_port = self.DeclareVectorInputPort("wrench_sensor", 6)
            if period_s > 0:
                # [z, ż] from `corrections_integrator` (C++), driven by the held `forcing`.
                self._z_port = self.DeclareVectorInputPort("z", 2 * n)
                self._declare_sampled(period_s)
            else:
                self._z_port = None
                self.DeclareContinuousState(2 * n)
                self.DeclareStateOutputPort("z", ContinuousStateIndex(0))
                self._declare_continuous()

        def _take_frames(self, arm, plant, force_feedforward: str):
            """The sensor, feedforward, tool and world frames of `plant` (this servo's scalar type)."""
            self._sensor_frame = plant.get_frame(arm.sensor_frame.index()) if arm.sensor_frame else None
            # J_F is the Jacobian of a frame fixed to this body, at the sensor origin.
            ff_frame = arm.last_body.body_frame() if force_feedforward == "last_link" else arm.sensor_frame
            self._feedforward_frame = plant.get_frame(ff_frame.index()) if ff_frame else None
            self._tool_frame = plant.get_frame(arm.tool_frame.index())
            self._world_frame, self._origin = plant.world_frame(), np.zeros(3)

        def _precompute(self, gains: ServoGains):
            """For the hot paths: the PD gains in N·m units, and eq. (7) as
            d/dt [z; ż] = A_z [z; ż] + [0; K·V]."""
            n = self._n
            self._Ik1 = gains.inertia * gains.K1
            self._Ik2 = gains.inertia * gains.K2  # τ_PD = Ik1·(z − Δq) + Ik2·(ż − Δq̇)
            self._A_z = np.block([[np.zeros((n, n)), np.eye(n)], [-np.diag(gains.K1), -np.diag(gains.K2)]])
            # [0; K·V] = KV·[Δq; Δq̇] (+ [0; K·M3·Δq̈] when M3 ≠ 0), eq. (7)'s forcing.
            V = np.hstack([gains.M1 * np.eye(n), gains.M2 * np.eye(n)])
            self._KV = np.vstack([np.zeros((n, 2 * n)), gains.K * V])
            self._KM3 = gains.K * gains.M3
            self._KM1, self._KM2 = gains.K * gains.M1, gains.K * gains.M2  # KV's diagonals, for the samples

        def _declare_sampled(self, period_s: float):
            n = self._n
            self._tau = self.DeclareDiscreteState(n)
            self._saturated = self.DeclareDiscreteState(n)
            # [0, K·V] (V held over the sample period, eq. 7) and the last sampled Δq̇ (for Δq̈).
            self._forcing = self.DeclareDiscreteState(2 * n)
            self._dqdot_previous = self.DeclareDiscreteState(n)
            self.DeclareStateOutputPort("tau", self._tau)
            self.DeclareStateOutputPort("saturated", self._saturated)
            self.DeclareStateOutputPort("forcing", self._forcing)
            self.DeclareInitializationDiscreteUpdateEvent(self._initialize)
            self.DeclarePeriodicDiscreteUpdateEvent(period_sec=period_s, offset_sec=0.0, update=self._sample)

        def _declare_continuous(self):
            # The law once per change of its inputs or of z, for both outputs.
            n = self._n
            inputs = {self.all_input_ports_ticket(), self.xc_ticket()}
            self._saturated_law = self.DeclareCacheEntry(
                "saturated_law",
                ValueProducer(allocate=lambda: AbstractValue.Make((None, None)), calc=self._calc_saturated_law),
                prerequisites_of_calc=inputs,
            )
            on_law = {self._saturated_law.ticket()}
            self.DeclareVectorOutputPort("tau", n, self._calc_tau, prerequisites_of_calc=on_law)
            self.DeclareVectorOutputPort("saturated", n, self._calc_saturated, prerequisites_of_calc=on_law)

        def _construct_copy(self, other, converter=None):
            arm, gains, kwargs = other._args
            Impl._construct(self, arm, gains, converter=converter, **kwargs)

        # -- the control law ------------------------------------------------------------------
        def _law(self, context):
            """(τ before saturation (N·m), x − x_d) at the context: eq. (8)."""
            n = self._n
            x = self._x_port.Eval(context)
            e = x - self._xd_port.Eval(context)
            z = self._z_port.Eval(context) if self._z_port else context.get_continuous_state_vector().CopyToVector()
            w = z - e  # [z − Δq, ż − Δq̇]
            if self._gravity or self._feedforward or self._ns_ratio < 1:
                self._plant.SetPositions(self._context, x[:n])
            pd = self._null_space_compliant_pd(w) if self._ns_ratio < 1 else self._Ik1 * w[:n] + self._Ik2 * w[n:]
            tau = pd + self._g.inertia * self._ad_port.Eval(context)
            if self._gravity:
                tau -= self._plant.CalcGravityGeneralizedForces(self._context)
            if self._feedforward:
                tau -= self._wrench_port.Eval(context) @ self._force_jacobian_in_S()
            return tau, e

        def _null_space_compliant_pd(self, w):
            """K_s (z − Δq) + C_s (ż − Δq̇) with the stiffness and damping softened along SF_0."""
            n = self._n
            W = self._plant.world_frame()
            J = self._plant.CalcJacobianSpatialVelocity(
                self._context, JacobianWrtVariable.kV, self._tool_frame, np.zeros(3), W, W
            )
            D = self._kernel_basis(J)
            tau = 0
            for S, r, e in ((self._Ik1, self._ns_ratio, w[:n]), (self._Ik2, np.sqrt(self._ns_ratio), w[n:])):
                SD = S[:, None] * D
                tau = tau + S * e - (1.0 - r) * SD @ np.linalg.solve(D.T @ SD, SD.T @ e)
            return tau

        def _force_jacobian_in_S(self):
            """J_F: 6×n spatial Jacobian of the feedforward frame's point at the sensor origin,
            expressed in the sensor frame S (so that N = −J_Fᵀ F_S takes the reading as it is)."""
            S = self._sensor_frame
            if self._feedforward_at_sensor:
                frame, p = S, self._origin
            else:
                frame = self._feedforward_frame
                p = S.CalcPose(self._context, frame).translation()
            return self._plant.CalcJacobianSpatialVelocity(
                self._context, JacobianWrtVariable.kV, frame, p, self._world_frame, S
            )

        def _saturate(self, tau):
            # ufunc reduce rather than ndarray.all(): the latter is a Python-level wrapper, and this
            # runs at every sample.
            if T is not float or np.logical_and.reduce(np.abs(tau) <= self._effort):
                return tau, self._none_saturated  # (Linearize: a small signal never saturates)
            clipped = np.clip(tau, -self._effort, self._effort)
            return clipped, (clipped != tau).astype(float)

        # -- sampled servo ----------------------------------------------------------------------
        def _update(self, context, discrete_state, with_ddq):
            tau, e = self._law(context)
            tau, saturated = self._saturate(tau)
            n = self._n
            forcing = np.zeros(2 * n)  # KV·e, elementwise (the same values as the product)
            forcing[n:] = self._KM1 * e[:n] + self._KM2 * e[n:]
            discrete_state.set_value(self._tau, tau)
            discrete_state.set_value(self._saturated, saturated)
            if self._KM3:  # Δq̈ by the backward difference of the sampled Δq̇ (read only when M3 ≠ 0)
                dqdot = e[n:]
                if with_ddq:
                    previous = context.get_discrete_state(self._dqdot_previous).get_value()
                    forcing[n:] += (self._KM3 / self._period_s) * (dqdot - previous)
                discrete_state.set_value(self._dqdot_previous, dqdot)
            discrete_state.set_value(self._forcing, forcing)

        def _initialize(self, context, discrete_state):
            self._update(context, discrete_state, with_ddq=False)

        def _sample(self, context, discrete_state):
            self._update(context, discrete_state, with_ddq=True)

        # -- continuous servo -------------------------------------------------------------------
        def _calc_saturated_law(self, context, value):
            value.set_value(self._saturate(self._law(context)[0]))

        def _calc_tau(self, context, output):
            output.SetFromVector(self._saturated_law.Eval(context)[0])

        def _calc_saturated(self, context, output):
            output.SetFromVector(self._saturated_law.Eval(context)[1])

        # -- eq. (7) ------------------------------------------------------------------------------
        def DoCalcTimeDerivatives(self, context, derivatives):
            if self._z_port is not None:
                return  # sampled: z is `corrections_integrator`'s state (Drake calls this with none)
            zeta = context.get_continuous_state_vector().CopyToVector()
            e = self._x_port.Eval(context) - self._xd_port.Eval(context)
            derivatives.SetFromVector(self._A_z @ zeta + self._KV @ e)

    return Impl


ServoWithCorrections = ServoWithCorrections_[None]


def corrections_integrator(servo) -> LinearSystem:
    """Eq. (7) between samples for a sampled servo: d/dt [z; ż] = A_z [z; ż] + forcing, the
    forcing [0; K·V] held by the servo. A C++ LinearSystem (state [z, ż], output = state), so
    the integrator's derivative evaluations run no Python; connect the servo's `forcing` to its
    input and its output to the servo's `z` (`kernel_drake.diagram` does)."""
    size = 2 * servo._n
    return LinearSystem(servo._A_z, np.eye(size), np.eye(size), np.zeros((size, size)))
