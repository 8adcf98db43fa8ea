"""The force-aware kernel law (ours, beyond the paper): self-motion toward the posture that holds the push.

The paper's law moves the independent joints at constant rates whatever the push. This law makes
their rates ω (rad/s) follow the gradient, along SF_0, of a smooth torque margin under the
*measured* wrench, so that an arm pushed beyond what its posture can hold self-moves — the tool
still — toward a posture that holds the push:

    τ(q) = g(q) − J_T(q)ᵀ·F_T                      static joint torques (N·m) for the push F_T
    r_j(q) = (τ_max,j − |τ_j(q)|) / τ_max,j        each joint's relative margin (1: unloaded, 0: at its limit)
    m(q) = −(1/β)·log Σ_j exp(−β·r_j(q))           soft-min of the r_j (≤ min_j r_j, within log(n)/β)
    ∇m = [∂m/∂s_1 … ∂m/∂s_k],  ∂m/∂s_i = (m(q + h·D_i) − m(q − h·D_i)) / 2h
    ω = c·k·h_gate(m)·(DᵀD)⁻¹·∇m,   h_gate = 1 below m_c − w, 0 above m_c, a cubic smoothstep between

with g(q) the gravity load (−`CalcGravityGeneralizedForces`), J_T the tool's 6×n spatial Jacobian
in W and F_T the measured wrench (torque N·m, force N) about the tool point, in W; D the kernel
direction (n×k, D[independent] = I, `kernel_drake.kinematics.kernel_law`); k (`gain_rad2_per_s`); m_c
(`comfortable_margin`) and w (`transition`); β (`softmin_sharpness`); h (`step_rad`). The scale
c ≤ 1 saturates ω at the rate caps |ω_i| ≤ `kernel.rate_rad_per_s`_i and the joint rate limits
|D·ω|_j ≤ v_max,j, keeping the direction of ω; then ω is halved (up to 4 times, then 0) while
the margin at the segment's end, q + period·D·ω, is below the margin at q: without it the ascent
overshoots and zigzags across the ridge where the least-loaded joint changes. Last, ω moves at
most a·period (a: `max_rate_change_rad_per_s2`) from the previous segment's rates: each anchor
steps the desired joint rates, and a step the servo must follow at once asks for an acceleration
torque on top of the push's (about 20 N·m per rad/s on the 8-joint arm's upper-arm roll, joint3,
for a few ms). Unlimited (a = 0), the law's first segment under a push (0 → 0.5 rad/s of joint3)
saturated it for 10 ms at 77 % of the static limit, where holding still held 99 %; a = 2 rad/s²
(steps of 0.1 rad/s at 50 ms anchors) still failed at 96 %; the default 0.5 rad/s² held 97.5 %
(`kernel-drake force-envelope --quick --arm 8`, direction sphere003).

**Why F_T about the tool, in W.** A push fixed in the world on the last link is, along SF_0, the
same wrench about the same point: the tool (and so the last link) does not move. So the measured
wrench, converted once at the measured configuration from the sensor frame S (about its origin)
to the tool point in W, is the F_T of every posture the margin compares. The sensor reads what
acts beyond it; taking that wrench to act on the last link gives every joint (joint 7 too) its
torque, as the servo's `last_link` feedforward does.

**Why finite differences along D.** The gradient wanted is the margin's derivative along the k
kernel directions only, not in all n joints: 2k margin evaluations (a gravity vector and a
Jacobian each, under a millisecond) per anchor, at the re-anchoring rate (tens of Hz), with O(h²)
error (at the start of diagrams/force_aware_push.yaml, h = 1e-3 rad differs from h = 1e-5 rad by
2e-6 relative). The analytic gradient needs ∂J/∂q·D and ∂g/∂q·D (an AutoDiffXd plant per anchor)
for no accuracy the law can use.

**The hold rule** is the linear law's (`LinearKernelLaw.direction`: singular, turning point, joint
limits); its velocity rule becomes the saturation above, so it holds only on a non-finite D.
"""

import numpy as np

from kernel_drake.kinematics.kernel_law import LinearKernelLaw
from kernel_drake.kinematics.law_config import ForceAwareConfig
from kernel_drake.kinematics.sensibility import jacobian

BACKTRACKS = 4  # halvings of a segment's rates that overshoot the margin's maximum


def tool_wrench_W(arm, q_measured, wrench_S) -> np.ndarray:
    """The sensor's wrench (torque N·m, force N; about the sensor origin, in S), at the measured
    configuration (rad), as F_T: about the tool point, in W."""
    plant, context = arm.plant, arm.context
    plant.SetPositions(context, *arm.instance_args, q_measured)
    X_WS = arm.sensor_frame.CalcPoseInWorld(context)
    R = X_WS.rotation().matrix()
    m_W, f_W = R @ np.asarray(wrench_S[:3]), R @ np.asarray(wrench_S[3:])
    p_TS_W = X_WS.translation() - arm.tool_frame.CalcPoseInWorld(context).translation()
    return np.concatenate([m_W + np.cross(p_TS_W, f_W), f_W])


def static_torques(arm, q, F_T) -> np.ndarray:
    """τ(q) = g(q) − J_T(q)ᵀ·F_T (N·m): the torques that hold the push F_T (tool point, W) at q."""
    return arm.gravity_torque_Nm(q) - jacobian(arm, q).T @ F_T


def soft_min(r, sharpness: float) -> float:
    """−(1/β)·log Σ exp(−β·r), computed stably (≤ min r, within log(len r)/β)."""
    r_min = float(np.min(r))
    return r_min - float(np.log(np.exp(-sharpness * (np.asarray(r) - r_min)).sum())) / sharpness


def torque_margin(arm, q, F_T, sharpness: float) -> float:
    """m(q): the soft-min over joints of (τ_max − |τ(q)|)/τ_max under the push F_T (dimensionless)."""
    limit = arm.effort_limit_Nm
    return soft_min((limit - np.abs(static_torques(arm, q, F_T))) / limit, sharpness)


def margin_gradient(arm, q, D, F_T, *, sharpness: float, step_rad: float) -> np.ndarray:
    """∇m along the kernel: ∂m/∂s_i = (m(q + h·D_i) − m(q − h·D_i))/2h for each column D_i (1/rad)."""
    gradient = np.empty(D.shape[1])
    for i in range(D.shape[1]):
        up = torque_margin(arm, q + step_rad * D[:, i], F_T, sharpness)
        down = torque_margin(arm, q - step_rad * D[:, i], F_T, sharpness)
        gradient[i] = (up - down) / (2.0 * step_rad)
    return gradient


def gate(m: float, comfortable: float, transition: float) -> float:
    """1 below comfortable − transition, 0 at and above comfortable, a cubic smoothstep between."""
    x = min(1.0, max(0.0, (comfortable - m) / transition))
    return x * x * (3.0 - 2.0 * x)


def margins_along(arm, q_rad, wrench_S, sharpness: float) -> np.ndarray:
    """m at each logged sample: the measured configurations (rows of q_rad, rad) under the
    readings (rows of wrench_S, sensor frame), as the law evaluates it at an anchor."""
    return np.array([torque_margin(arm, q, tool_wrench_W(arm, q, w), sharpness) for q, w in zip(q_rad, wrench_S)])


class ForceAwareKernelLaw(LinearKernelLaw):
    """The law of the module docstring on top of the linear law's hold rule; `rate_rad_per_s` are
    the caps of |ω_i|. `rates(q, D, F_T)` gives ω; `anchor(..., omega=ω)` a segment at those rates
    (zero rates when no ω is given: the first anchor, before any reading)."""

    def __init__(self, arm, independent, rate_rad_per_s, config: ForceAwareConfig, **hold):
        super().__init__(arm, independent, np.abs(np.asarray(rate_rad_per_s, float)), **hold)
        self.config = config

    def margin(self, q, F_T) -> float:
        """The torque margin m(q) (dimensionless) under the push F_T (tool point, W)."""
        return torque_margin(self.arm, q, F_T, self.config.softmin_sharpness)

    def gradient(self, q, D, F_T) -> np.ndarray:
        """∇m along the kernel directions D (1/rad) at q under the push F_T (tool point, W)."""
        c = self.config
        return margin_gradient(self.arm, q, D, F_T, sharpness=c.softmin_sharpness, step_rad=c.step_rad)

    def rates(self, q, D, F_T, period_s: float = 0.0, omega_previous=None) -> np.ndarray:
        """ω (rad/s, one per independent joint): `target_rates`, then within `max_rate_change_rad_per_s2`
        × `period_s` of the previous segment's rates `omega_previous` (if given)."""
        omega = self.target_rates(q, D, F_T, period_s)
        limit = self.config.max_rate_change_rad_per_s2 * period_s
        if omega_previous is None or limit == 0.0:
            return omega
        previous = np.asarray(omega_previous, float)
        return previous + np.clip(omega - previous, -limit, limit)

    def target_rates(self, q, D, F_T, period_s: float = 0.0) -> np.ndarray:
        """k·gate(m)·(DᵀD)⁻¹·∇m (rad/s), scaled into the caps and rate limits; with `period_s` > 0
        halved (at most `BACKTRACKS` times, then 0) while the margin at the segment's end
        q + period·D·ω is below the margin at q (no overshoot across a ridge)."""
        c = self.config
        m = self.margin(q, F_T)
        on = gate(m, c.comfortable_margin, c.transition)
        if on == 0.0:
            return np.zeros(self.m)
        # The steepest ascent within SF_0 in joint space: q̇ = P·∇_q m = D·(DᵀD)⁻¹·∇m.
        omega = c.gain_rad2_per_s * on * np.linalg.solve(D.T @ D, self.gradient(q, D, F_T))
        with np.errstate(divide="ignore", invalid="ignore"):
            scale = min(1.0, np.min(self.omega / np.abs(omega)), np.min(self.v_limit / np.abs(D @ omega)))
        if not np.isfinite(scale):
            return np.zeros(self.m)
        omega = omega * scale
        for _ in range(BACKTRACKS if period_s > 0 else 0):
            if self.margin(q + period_s * (D @ omega), F_T) >= m:
                return omega
            omega = 0.5 * omega
        return omega if period_s == 0 else np.zeros(self.m)

    def within_velocity_limits(self, D) -> bool:
        """True when D is finite: the force-aware rates are scaled into the velocity limits themselves."""
        return bool(np.isfinite(D).all())  # the rates are saturated at the limits (`rates`)
