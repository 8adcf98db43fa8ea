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
must be stable: `kernel_drake.sim.scenario.validate` rejects gains that are not.

**Sampling.** With `period_s` > 0 the servo is a digital controller: every period it samples
its inputs, computes τ (held, zero-order) and V (held over [t_i, t_i+1], as eq. 7 is written),
and Δq̈ is the backward difference of the sampled Δq̇; between samples z follows eq. (7) with
the held forcing [0; K·V]. With `period_s` = 0 it is continuous (τ and V computed from the
inputs at every evaluation; M3 must be 0), for `Linearize`.

**As a diagram.** `ServoWithCorrections` is a Drake Diagram of C++ systems. Sampled, with r = 1
and M3 = 0 (the paper's servo): its inputs, z and the law's other terms side by side (`inputs`, a
Multiplexer), one MatrixGain (`law`, `sampled_law_matrix`: eq. (7)'s forcing K·V and eq. (8)'s
torque are linear in x, x_d, z, q̈_d and the terms), one ZeroOrderHold of both at the servo period
(`hold`), eq. (7)'s [z, ż] as the state of a `LinearSystem` (`corrections`) driven by the held
forcing, the model's gravity (`InverseDynamics` in gravity mode on the model's context) and a
`Saturation`. Otherwise (continuous, M3 ≠ 0, null-space compliance): the error and the forcing
(Adder, Gain, MatrixGain), `corrections`, the PD gains and Ī·q̈_d, the gravity, ZeroOrderHolds
(`hold_forcing`, `hold_tau`) and the `Saturation`. Python runs only where Drake has no system
(below: −J_Fᵀ F and the null-space-compliant PD, once per sample; the saturation flags, when read).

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
per sample; default `kernel_drake.kinematics.sensibility.kernel_svd`; the diagram passes the kernel law's
6×6 solve, cheaper). The damping S2 = Ī·K2 is treated alike with √r, keeping
the damping ratio. A push then deflects the arm mostly along the kernel, where the tool does
not move. r = 1 is the plain diagonal servo.

**Damping feedforward** (`damping_feedforward`, off by default as in eq. 8): + B·q̇_d, the viscous
joint damping of the servo's model at the desired rates. A model with damped joints and little
inertia (the xArm 7 of example-robot-data: 2-10 N·m·s, no rotor inertia) otherwise lags each
moving joint by B·q̇_d/(Ī·K1) and the tool pose drifts along the self-motion.

**Friction feedforward** (`friction_feedforward`, off by default as in eq. 8): + τ̂_f(q̇_d), the
servo's model of the joint friction (`kernel_drake.systems.hardware.friction`: Coulomb, Stribeck,
viscous, the tanh of the model) at the desired rates. Without it the kernel self-motion drags every
moving joint through its Coulomb friction and the PD pays it with a lag F_c/(Ī·K1); that lag is
not along the kernel, so the tool pose moves.

Torques saturate at the model's effort limits; `saturated` says which joints did (0/1).

**The Python parts**, what Drake has no system for:

* `ServoModelTerms`: the terms of eq. (8) that need the servo model's kinematics — the force
  feedforward −J_Fᵀ F (J_F in the sensor frame) and, with `null_space_stiffness_ratio` < 1, the
  PD softened along SF_0; evaluated once per servo sample;
* `SaturationFlags`: which joints' torques are beyond their effort limits; evaluated only when read.

Both are scalar-convertible to AutoDiffXd (for `Linearize` of a continuous-time servo).
"""

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.controllers import InverseDynamics
from pydrake.systems.framework import Diagram, DiagramBuilder, LeafSystem_
from pydrake.systems.primitives import (
    Adder,
    Demultiplexer,
    Gain,
    LinearSystem,
    MatrixGain,
    Multiplexer,
    PassThrough,
    Saturation,
    ZeroOrderHold,
)
from pydrake.systems.scalar_conversion import TemplateSystem

from kernel_drake.kinematics.sensibility import kernel_svd
from kernel_drake.systems.hardware.friction import JointFriction, compiled
from kernel_drake.systems.servo_config import ServoConfig

# How far Ī_j may exceed the inertia joint j has while the others are free, 1/(M⁻¹)_jj.
MAX_INERTIA_OVERSTATEMENT = 2.0


def servo_inertia(M: np.ndarray) -> np.ndarray:
    """Ī: the diagonal of the mass matrix M, each entry capped at `MAX_INERTIA_OVERSTATEMENT`/(M⁻¹)_jj.

    A diagonal PD scaled by Ī gives the coupled arm modes of bandwidth ω·√λ, λ the eigenvalues of
    M⁻¹Ī. Where the joints' inertias are barely coupled, M_jj·(M⁻¹)_jj ≈ 1 and λ ≈ 1 (1.15 at most
    for the paper arm, where the cap changes nothing); along a long chain of light links the
    diagonal overstates what each joint moves by far more (48× for joint 5 of the procedural
    20-joint arm), λ_max reaches 88, and the damping gives a mode at −7000 1/s, beyond the servo's
    sample rate and the fixed-step integrator's stability (it is unstable from t = 0). The cap keeps
    λ_max ≤ 5 there."""
    diagonal = np.diagonal(M).copy()
    free = 1.0 / np.diagonal(np.linalg.inv(M))
    return np.minimum(diagonal, MAX_INERTIA_OVERSTATEMENT * free)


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
        """K1 = ω², K2 = 2ζω for every joint; Ī = `servo_inertia` of M(q0) of the plant (rotor inertia included)."""
        arm.plant.SetPositions(arm.context, q0)
        inertia = servo_inertia(arm.plant.CalcMassMatrix(arm.context))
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

    def correction_matrices(self) -> tuple[np.ndarray, np.ndarray]:
        """Eq. (7) as d/dt [z; ż] = A_z [z; ż] + KV·[Δq; Δq̇] (+ [0; K·M3·Δq̈]): (A_z, KV), 2n×2n each."""
        n = self.K1.size
        A_z = np.block([[np.zeros((n, n)), np.eye(n)], [-np.diag(self.K1), -np.diag(self.K2)]])
        KV = np.vstack([np.zeros((n, 2 * n)), np.hstack([self.K * self.M1 * np.eye(n), self.K * self.M2 * np.eye(n)])])
        return A_z, KV

    def pd_matrix(self) -> np.ndarray:
        """[Ī·K1, Ī·K2] (n×2n, N·m/rad, N·m·s/rad): eq. (8)'s PD on [z − Δq, ż − Δq̇]."""
        return np.hstack([np.diag(self.inertia * self.K1), np.diag(self.inertia * self.K2)])


def sampled_law_matrix(gains: ServoGains, signs, damping=0) -> np.ndarray:
    """The sampled law as one matrix G (2n × (7n + n·len(signs))): [K·V; τ] = G·[x, x_d, z, q̈_d, terms],
    K·V = K (M1 Δq + M2 Δq̇) (eq. 7's forcing of ż), τ = Ī K1 (z − Δq) + Ī K2 (ż − Δq̇) + Ī q̈_d + B q̇_d
    + Σ sign·term (eq. 8; B the joints' damping with `damping_feedforward`, else 0)."""
    n = gains.K1.size
    eye = np.eye(n)
    G = np.zeros((2 * n, 7 * n + n * len(signs)))
    KV = np.hstack([gains.K * gains.M1 * eye, gains.K * gains.M2 * eye])
    PD = gains.pd_matrix()
    G[:n, : 2 * n], G[:n, 2 * n : 4 * n] = KV, -KV
    G[n:, : 2 * n], G[n:, 2 * n : 4 * n], G[n:, 4 * n : 6 * n] = -PD, PD, PD
    G[n:, 3 * n : 4 * n] += np.diag(np.broadcast_to(damping, n))
    G[n:, 6 * n : 7 * n] = np.diag(gains.inertia)
    for i, sign in enumerate(signs):
        G[n:, (7 + i) * n : (8 + i) * n] = sign * eye
    return G


def add_gravity_compensation(builder, arm):
    """−τ_g(q) of the servo's model (`InverseDynamics` in gravity mode on the model's context, so a
    perturbed model keeps its inertias), on the exported input "x_measured"; returns its output port."""
    gravity = builder.AddNamedSystem("gravity", InverseDynamics(
        arm.plant, InverseDynamics.InverseDynamicsMode.kGravityCompensation, arm.context))  # fmt: skip
    builder.ConnectInput("x_measured", gravity.get_input_port_estimated_state())
    return gravity.get_output_port_generalized_force()


def joint_damping(arm) -> np.ndarray:
    """B (n, N·m·s/rad): the viscous damping of the servo model's joints, on its context (so a
    perturbed model keeps its own)."""
    return np.array([float(joint.GetDamping(arm.context)) for joint in arm.joints])


def add_damping_feedforward(builder, arm):
    """B·q̇_d (N·m): `joint_damping` at the desired rates, on the exported input "x_desired"; returns
    its output port."""
    n = arm.n
    damping = joint_damping(arm)
    gain = builder.AddNamedSystem("damping_feedforward", MatrixGain(np.hstack([np.zeros((n, n)), np.diag(damping)])))
    builder.ConnectInput("x_desired", gain.get_input_port())
    return gain.get_output_port()


def add_friction_model(builder, friction: JointFriction):
    """τ_f(q̇_d) (N·m): the servo model's joint friction at the desired rates (`compiled(friction)`,
    C++, "friction_model"), on the exported input "x_desired"; returns its output port."""
    model = builder.AddNamedSystem("friction_model", compiled(friction))
    builder.ConnectInput("x_desired", model.get_input_port())
    return model.get_output_port()


def add_friction_feedforward(builder, friction: JointFriction):
    """τ̂_f(q̇_d) (N·m): `add_friction_model` negated, the torque that pays it; returns its output port."""
    pay = builder.AddNamedSystem("friction_feedforward", Gain(-1.0, friction.size))
    builder.Connect(add_friction_model(builder, friction), pay.get_input_port())
    return pay.get_output_port()


def saturation_flags(tau_Nm, effort_Nm) -> np.ndarray:
    """1 where |τ| (N·m, before the saturation) exceeds the effort limit (N·m), else 0: the
    `saturated` output's function, also for a log of `tau_unsaturated` after the run."""
    return (np.abs(tau_Nm) > effort_Nm).astype(float)


def add_saturation(builder, raw, effort_Nm) -> None:
    """The outputs `tau`: the law `raw` clipped to the effort limits (N·m), `saturated`: 1 where
    it was clipped, and `tau_unsaturated`: `raw` itself."""
    clip = builder.AddNamedSystem("saturation", Saturation(-effort_Nm, effort_Nm))
    builder.Connect(raw, clip.get_input_port())
    builder.ExportOutput(clip.get_output_port(), "tau")
    builder.ExportOutput(raw, "tau_unsaturated")
    flags = builder.AddNamedSystem("saturated", SaturationFlags(effort_Nm))
    builder.Connect(raw, flags.get_input_port())
    builder.ExportOutput(flags.get_output_port(), "saturated")


def python_parts(servo: Diagram) -> list:
    """The subsystems of a servo diagram written in Python (`kernel_drake.systems.servo`)."""
    return [s for s in servo.GetSystems() if isinstance(s, (ServoModelTerms_[float], SaturationFlags_[float]))]


class ServoWithCorrections(Diagram):
    """The servo as a Drake diagram: inputs `x_measured` (2n: q, q̇), `x_desired` (2n), `a_desired`
    (n), `wrench_sensor` (6: torque N·m, force N, sensor frame); outputs `tau` (n, N·m, saturated),
    `saturated` (n, 0/1), `tau_unsaturated` (n, N·m, the law before the saturation; a run logs it
    and computes the flags after, `saturation_flags` with `effort_limit_Nm`) and `z` (2n: z rad,
    ż rad/s). Its C++ parts: the error, eq. (7)'s
    `corrections` (a LinearSystem), the PD gains, Ī·q̈_d, the model's gravity (InverseDynamics), the
    holds and the saturation; its Python part, `ServoModelTerms` (`model_terms`), only where the law
    needs the model's Jacobian (force feedforward, null-space compliance), once per sample.

    `friction` (a `JointFriction`, or None) is the servo's model of the joint friction, fed forward
    at the desired rates (`friction_feedforward`).

    With `feedforward_input` (a sampled servo, the sensor-frame feedforward, r = 1) the servo has no
    Python part: −J_Fᵀ F comes in on the input `tau_feedforward` (n, N·m), written at each sample by
    the force sensor with its reading (`ForceSensorModel`'s `feedforward_model`), and is added to the
    held law: the same torque, sum for sum, with one Python entry point per sample fewer.

    A sampled servo's holds start from the law at the initial state: `make_simulator` calls
    `latch(context)` (a Simulator built elsewhere starts them at zero until the sample at t = 0)."""

    def __init__(self, arm, gains: ServoGains, *, period_s: float, gravity_compensation: bool = True,
                 force_feedforward: str = "sensor_frame", null_space_stiffness_ratio: float = 1.0,
                 kernel_basis: Callable[[np.ndarray], np.ndarray] | None = None,
                 damping_feedforward: bool = False, friction: JointFriction | None = None,
                 feedforward_input: bool = False):  # fmt: skip
        super().__init__()
        self.n, self.period_s, self._holds = arm.n, period_s, []
        self.effort_limit_Nm = np.asarray(arm.effort_limit_Nm, float)
        if feedforward_input and not (period_s > 0 and force_feedforward == "sensor_frame"
                                      and null_space_stiffness_ratio == 1):  # fmt: skip
            raise ValueError("feedforward_input: for a sampled servo with the sensor-frame feedforward and r = 1")
        builder = DiagramBuilder()
        if period_s > 0 and null_space_stiffness_ratio == 1 and not gains.K * gains.M3:
            raw = self._add_sampled_law(builder, arm, gains, gravity_compensation=gravity_compensation,
                                        force_feedforward=force_feedforward, kernel_basis=kernel_basis,
                                        damping_feedforward=damping_feedforward, friction=friction,
                                        feedforward_input=feedforward_input)  # fmt: skip
            add_saturation(builder, raw, arm.effort_limit_Nm)
            builder.BuildInto(self)
            return
        error, z = self._add_corrections(builder, gains)
        terms = self._add_torque_terms(builder, arm, gains, error, z, gravity_compensation=gravity_compensation,
                                       force_feedforward="none" if feedforward_input else force_feedforward,
                                       kernel_basis=kernel_basis,
                                       null_space_stiffness_ratio=null_space_stiffness_ratio)  # fmt: skip
        if damping_feedforward:
            terms.append(add_damping_feedforward(builder, arm))
        if friction is not None:
            terms.append(add_friction_feedforward(builder, friction))
        total = builder.AddNamedSystem("law", Adder(len(terms), self.n))
        for i, port in enumerate(terms):
            builder.Connect(port, total.get_input_port(i))
        raw = self._held(builder, "hold_tau", total.get_output_port())
        if feedforward_input:  # −J_Sᵀ F, written by the sensor at each sample: added to the held law
            with_feedforward = builder.AddNamedSystem("law_with_feedforward", Adder(2, self.n))
            builder.Connect(raw, with_feedforward.get_input_port(0))
            builder.ExportInput(with_feedforward.get_input_port(1), "tau_feedforward")
            raw = with_feedforward.get_output_port()
        add_saturation(builder, raw, arm.effort_limit_Nm)
        builder.BuildInto(self)

    def _add_sampled_law(self, builder, arm, gains: ServoGains, *, gravity_compensation, force_feedforward,
                         kernel_basis, damping_feedforward, friction, feedforward_input):  # fmt: skip
        """The sampled servo (r = 1, M3 = 0) in few C++ systems: the inputs and the law's other terms
        side by side (`inputs`, a Multiplexer: x, x_d, z, q̈_d, then the terms), one MatrixGain
        (`law`, `sampled_law_matrix`) giving eq. (7)'s forcing K·V and eq. (8)'s torque, both held by
        one ZeroOrderHold (`hold`), [z, ż] the state of `corrections` driven by the held forcing;
        returns the port of the held torque (+ −J_Sᵀ F from `tau_feedforward` with `feedforward_input`)."""
        n = self.n
        model = ServoModelTerms(arm, gains, force_feedforward="none" if feedforward_input else force_feedforward,
                                kernel_basis=kernel_basis, null_space_stiffness_ratio=1.0)  # fmt: skip
        feeds_forward = model.HasInputPort("wrench_sensor")
        count = int(gravity_compensation) + int(feeds_forward) + int(friction is not None)
        inputs = builder.AddNamedSystem("inputs", Multiplexer([2 * n, 2 * n, 2 * n, n] + [n] * count))
        terms = []  # (the port of a term of eq. (8), its sign)
        builder.ExportInput(inputs.get_input_port(0), "x_measured")
        builder.ExportInput(inputs.get_input_port(1), "x_desired")
        builder.ExportInput(inputs.get_input_port(3), "a_desired")
        if gravity_compensation:
            terms.append((add_gravity_compensation(builder, arm), 1.0))
        if feeds_forward:
            builder.AddNamedSystem("model_terms", model)
            builder.ConnectInput("x_measured", model.GetInputPort("x_measured"))
            builder.ExportInput(model.GetInputPort("wrench_sensor"), "wrench_sensor")
            terms.append((model.GetOutputPort("tau_model"), 1.0))
        else:  # the sensor's reading is not read here: the port is there, read by nothing
            unused = builder.AddNamedSystem("wrench_unused", PassThrough(6))
            builder.ExportInput(unused.get_input_port(), "wrench_sensor")
        if friction is not None:  # τ̂_f(q̇_d), paid: with the sign −1 in the law's matrix
            terms.append((add_friction_model(builder, friction), -1.0))
        for i, (port, _) in enumerate(terms):
            builder.Connect(port, inputs.get_input_port(4 + i))
        damping = joint_damping(arm) if damping_feedforward else 0
        law = builder.AddNamedSystem("law", MatrixGain(sampled_law_matrix(gains, [s for _, s in terms], damping)))
        builder.Connect(inputs.get_output_port(), law.get_input_port())
        held = self._held(builder, "hold", law.get_output_port())
        A_z, _ = gains.correction_matrices()
        B = np.vstack([np.zeros((n, 2 * n)), np.hstack([np.eye(n), np.zeros((n, n))])])  # ż' += K·V
        corrections = builder.AddNamedSystem(
            "corrections", LinearSystem(A_z, B, np.eye(2 * n), np.zeros((2 * n, 2 * n)))
        )
        builder.Connect(held, corrections.get_input_port())
        builder.Connect(corrections.get_output_port(), inputs.get_input_port(2))
        builder.ExportOutput(corrections.get_output_port(), "z")
        split = builder.AddNamedSystem("split", Demultiplexer([n, n]))
        builder.Connect(held, split.get_input_port())
        if not feedforward_input:
            return split.get_output_port(1)
        # −J_Sᵀ F, written by the sensor at each sample: added to the held law
        with_feedforward = builder.AddNamedSystem("law_with_feedforward", Adder(2, n))
        builder.Connect(split.get_output_port(1), with_feedforward.get_input_port(0))
        builder.ExportInput(with_feedforward.get_input_port(1), "tau_feedforward")
        return with_feedforward.get_output_port()

    def _held(self, builder, name: str, port):
        """`port` through a ZeroOrderHold at the servo period (sampled servo), or itself (continuous)."""
        if self.period_s <= 0:
            return port
        hold = builder.AddNamedSystem(name, ZeroOrderHold(self.period_s, port.size()))
        builder.Connect(port, hold.get_input_port())
        self._holds.append(hold)
        return hold.get_output_port()

    def _add_corrections(self, builder, gains: ServoGains):
        """e = x − x_d and eq. (7): d/dt [z; ż] = A_z [z; ż] + [0; K·V], V = M1 Δq + M2 Δq̇ (+ M3 Δq̈
        by the backward difference of the sampled Δq̇), the forcing held over the sample period;
        returns the ports of e and of [z, ż]."""
        n, K = self.n, gains.K
        A_z, KV = gains.correction_matrices()
        error = builder.AddNamedSystem("error", Adder(2, 2 * n))
        minus_xd = builder.AddNamedSystem("minus_x_desired", Gain(-1.0, 2 * n))
        builder.ExportInput(error.get_input_port(0), "x_measured")
        builder.ExportInput(minus_xd.get_input_port(), "x_desired")
        builder.Connect(minus_xd.get_output_port(), error.get_input_port(1))
        forcing = builder.AddNamedSystem("forcing", MatrixGain(KV))
        builder.Connect(error.get_output_port(), forcing.get_input_port())
        forcing_port = forcing.get_output_port()
        if K * gains.M3 and self.period_s > 0:
            forcing_port = self._add_acceleration_term(builder, error, forcing_port, K * gains.M3)
        size = 2 * n
        corrections = builder.AddNamedSystem(
            "corrections", LinearSystem(A_z, np.eye(size), np.eye(size), np.zeros((size, size)))
        )
        builder.Connect(self._held(builder, "hold_forcing", forcing_port), corrections.get_input_port())
        builder.ExportOutput(corrections.get_output_port(), "z")
        return error.get_output_port(), corrections.get_output_port()

    def _add_acceleration_term(self, builder, error, forcing_port, KM3: float):
        """forcing + [0; (K·M3/T)(Δq̇ − Δq̇ at the previous sample)]."""
        n = self.n
        dqdot = builder.AddNamedSystem("dqdot", MatrixGain(np.hstack([np.zeros((n, n)), np.eye(n)])))
        builder.Connect(error.get_output_port(), dqdot.get_input_port())
        previous = self._held(builder, "hold_dqdot", dqdot.get_output_port())
        step = np.vstack([np.zeros((n, 2 * n)), (KM3 / self.period_s) * np.hstack([np.eye(n), -np.eye(n)])])
        ddq = builder.AddNamedSystem("acceleration_term", MatrixGain(step))
        both = builder.AddNamedSystem("dqdot_and_previous", Multiplexer([n, n]))
        builder.Connect(dqdot.get_output_port(), both.get_input_port(0))
        builder.Connect(previous, both.get_input_port(1))
        builder.Connect(both.get_output_port(), ddq.get_input_port())
        total = builder.AddNamedSystem("forcing_with_acceleration", Adder(2, 2 * n))
        builder.Connect(forcing_port, total.get_input_port(0))
        builder.Connect(ddq.get_output_port(), total.get_input_port(1))
        return total.get_output_port()

    def _add_torque_terms(self, builder, arm, gains, error, z, *, gravity_compensation, force_feedforward,
                          null_space_stiffness_ratio, kernel_basis) -> list:  # fmt: skip
        """Eq. (8)'s terms, in the order they are summed: the PD on w = [z − Δq, ż − Δq̇], Ī·q̈_d,
        the model's gravity compensation −τ_g(q), and `ServoModelTerms` (−J_Fᵀ F, and the PD itself
        with null-space compliance)."""
        n = self.n
        minus_e = builder.AddNamedSystem("minus_error", Gain(-1.0, 2 * n))
        builder.Connect(error, minus_e.get_input_port())
        w = builder.AddNamedSystem("w", Adder(2, 2 * n))
        builder.Connect(z, w.get_input_port(0))
        builder.Connect(minus_e.get_output_port(), w.get_input_port(1))
        terms = []
        if null_space_stiffness_ratio == 1:
            pd = builder.AddNamedSystem("pd", MatrixGain(gains.pd_matrix()))
            builder.Connect(w.get_output_port(), pd.get_input_port())
            terms.append(pd.get_output_port())
        inertia = builder.AddNamedSystem("inertia", Gain(gains.inertia))
        builder.ExportInput(inertia.get_input_port(), "a_desired")
        terms.append(inertia.get_output_port())
        if gravity_compensation:
            terms.append(add_gravity_compensation(builder, arm))
        model = ServoModelTerms(arm, gains, force_feedforward=force_feedforward, kernel_basis=kernel_basis,
                                null_space_stiffness_ratio=null_space_stiffness_ratio)  # fmt: skip
        if model.HasInputPort("wrench_sensor") or model.HasInputPort("w"):
            builder.AddNamedSystem("model_terms", model)
            builder.ConnectInput("x_measured", model.GetInputPort("x_measured"))
            if model.HasInputPort("w"):
                builder.Connect(w.get_output_port(), model.GetInputPort("w"))
            terms.append(model.GetOutputPort("tau_model"))
        if model.HasInputPort("wrench_sensor"):
            builder.ExportInput(model.GetInputPort("wrench_sensor"), "wrench_sensor")
        else:  # the sensor's reading is not fed forward: the port is there, read by nothing
            unused = builder.AddNamedSystem("wrench_unused", PassThrough(6))
            builder.ExportInput(unused.get_input_port(), "wrench_sensor")
        return terms

    def python_parts(self) -> list:
        """Its subsystems written in Python (`kernel_drake.systems.servo`)."""
        return python_parts(self)

    def latch(self, context) -> None:
        """Start a sampled servo's holds from the law at `context` (this servo's, in a root
        context): as the sample at t = 0 will, so that what is logged and fed at t = 0 is the law's."""
        for hold in self._holds:
            hold_context = self.GetMutableSubsystemContext(hold, context)
            hold_context.SetDiscreteState(hold.get_input_port().Eval(hold_context))


@TemplateSystem.define("ServoModelTerms_", T_list=[float, AutoDiffXd])
def ServoModelTerms_(T):
    """The template of `ServoModelTerms` (T: float or AutoDiffXd): the servo's model terms `tau_model` (N·m)."""

    class Impl(LeafSystem_[T]):
        """The servo's terms that need its model's kinematics, for which Drake has no system:
        input `x_measured` (2n); with feedforward `wrench_sensor` (6: torque N·m, force N, in S);
        with null-space compliance `w` (2n: [z − Δq, ż − Δq̇]); output `tau_model` (n, N·m) =
        K_s (z − Δq) + C_s (ż − Δq̇) (with compliance) − J_Fᵀ F. Scalar-convertible to AutoDiffXd."""

        def _construct(self, arm, gains, *, force_feedforward: str, null_space_stiffness_ratio: float,
                       kernel_basis=None, converter=None):  # fmt: skip
            LeafSystem_[T].__init__(self, converter)
            self._args = (arm, gains, dict(force_feedforward=force_feedforward, kernel_basis=kernel_basis,
                                           null_space_stiffness_ratio=null_space_stiffness_ratio))  # fmt: skip
            n = self._n = arm.n
            plant = self._plant = arm.plant if T is float else arm.plant.ToAutoDiffXd()
            # Scratch for the kinematics; a copy of the model's context (its parameters may be perturbed,
            # `kernel_drake.systems.hardware.model_error`; AutoDiffXd: the defaults).
            self._context = arm.context.Clone() if T is float else plant.CreateDefaultContext()
            self._take_frames(arm, plant, force_feedforward)
            self._feedforward = force_feedforward != "none" and arm.sensor_joint is not None
            self._feedforward_at_sensor = force_feedforward != "last_link"
            self._ns_ratio = null_space_stiffness_ratio
            self._Ik1, self._Ik2 = gains.inertia * gains.K1, gains.inertia * gains.K2
            self._kernel_basis = kernel_basis if kernel_basis is not None else kernel_svd
            self._x_port = self.DeclareVectorInputPort("x_measured", 2 * n)
            self._wrench_port = self.DeclareVectorInputPort("wrench_sensor", 6) if self._feedforward else None
            self._w_port = self.DeclareVectorInputPort("w", 2 * n) if null_space_stiffness_ratio < 1 else None
            self.DeclareVectorOutputPort("tau_model", n, self._calc_tau_model)

        def _construct_copy(self, other, converter=None):
            arm, gains, kwargs = other._args
            Impl._construct(self, arm, gains, converter=converter, **kwargs)

        def _take_frames(self, arm, plant, force_feedforward: str):
            """The sensor, feedforward, tool and world frames of `plant` (this system's scalar type)."""
            self._sensor_frame = plant.get_frame(arm.sensor_frame.index()) if arm.sensor_frame else None
            # J_F is the Jacobian of a frame fixed to this body, at the sensor origin.
            ff_frame = arm.last_body.body_frame() if force_feedforward == "last_link" else arm.sensor_frame
            self._feedforward_frame = plant.get_frame(ff_frame.index()) if ff_frame else None
            self._tool_frame = plant.get_frame(arm.tool_frame.index())
            self._world_frame, self._origin = plant.world_frame(), np.zeros(3)

        def _calc_tau_model(self, context, output):
            # At every servo sample: the model's kinematics once, for both terms.
            self._plant.SetPositions(self._context, self._x_port.Eval(context)[: self._n])
            if self._w_port is None:
                output.SetFromVector(-(self._wrench_port.Eval(context) @ self._force_jacobian_in_S()))
                return
            tau = self._null_space_compliant_pd(self._w_port.Eval(context))
            if self._feedforward:
                tau -= self._wrench_port.Eval(context) @ self._force_jacobian_in_S()
            output.SetFromVector(tau)

        def _null_space_compliant_pd(self, w):
            """K_s (z − Δq) + C_s (ż − Δq̇) with the stiffness and damping softened along SF_0."""
            n = self._n
            W = self._world_frame
            J = self._plant.CalcJacobianSpatialVelocity(
                self._context, JacobianWrtVariable.kV, self._tool_frame, self._origin, W, W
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

    return Impl


ServoModelTerms = ServoModelTerms_[None]


@TemplateSystem.define("SaturationFlags_", T_list=[float, AutoDiffXd])
def SaturationFlags_(T):
    """The template of `SaturationFlags` (T: float or AutoDiffXd): the torques beyond their effort limits."""

    class Impl(LeafSystem_[T]):
        """Input `tau` (n, N·m, before saturation); output `saturated` (n): 1 where |τ_j| exceeds
        the effort limit (N·m), else 0. Computed only when read (the loggers, the watchdog)."""

        def _construct(self, effort_Nm, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._effort = np.asarray(effort_Nm, float)
            self._tau_port = self.DeclareVectorInputPort("tau", self._effort.size)
            self.DeclareVectorOutputPort("saturated", self._effort.size, self._calc_saturated)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._effort, converter=converter)

        def _calc_saturated(self, context, output):
            output.SetFromVector(saturation_flags(self._tau_port.Eval(context), self._effort))

    return Impl


SaturationFlags = SaturationFlags_[None]
