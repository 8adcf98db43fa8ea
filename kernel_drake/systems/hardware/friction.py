"""JointFriction: Coulomb + Stribeck + viscous friction in the joints, as a generalized force.

MultibodyPlant models no joint dry friction (Drake issue 18932), so a system reads the plant
state and its output is wired to the plant's applied generalized force input:

    τ_f,j = −(F_c,j + F_s,j·exp(−(q̇_j/v_s)²))·tanh(q̇_j/ε_j) − b_j·q̇_j        (N·m, joint side)

The tanh regularises the sign: near rest the friction is a damper of slope (F_c + F_s)/ε, so a
joint under a steady torque τ below the breakaway level F_c + F_s creeps at ε·atanh(τ/(F_c+F_s))
instead of sticking exactly, and above it accelerates. An explicit integrator with step h stays
accurate while that slope is small against the joint's inertia: ε = 0 asks for the smallest ε
with h·λ_max(M⁻¹·D) ≤ 0.5, D = diag((F_c+F_s)/ε), M the mass matrix at the start
(`smoothing_for`); a given ε with h·λ_max(M⁻¹·D) > 1 is refused (`hardware_diagram`).

The diagram evaluates it at every derivative evaluation (2000/s at RK2, 1 ms), so it runs there as
`compiled(friction)`, the same expression in a Drake `SymbolicVectorSystem` (C++, no Python call;
equal to `JointFriction.torque` to rounding, ~1e-15 N·m: `tests/test_hardware.py`).
"""

import numpy as np
from pydrake.symbolic import MakeVectorVariable, exp, tanh
from pydrake.systems.primitives import SymbolicVectorSystem

SLOPE_STEP_FRACTION = 0.5  # h · slope / inertia of the auto-chosen ε
MAX_STEP_FRACTION = 1.0  # refused beyond (RK2's real-axis stability limit is 2)


def smoothing_for(breakaway_Nm: np.ndarray, mass_matrix: np.ndarray, step_s: float) -> np.ndarray:
    """ε per joint (rad/s): h·(F_c+F_s)/ε = SLOPE_STEP_FRACTION·M_jj for each joint, then all ε
    scaled up together until h·λ_max(M⁻¹·D) ≤ SLOPE_STEP_FRACTION (the joints are coupled)."""
    eps = np.maximum(breakaway_Nm * step_s / (SLOPE_STEP_FRACTION * np.diag(mass_matrix)), 1e-9)
    ratio = stiffness_ratio(breakaway_Nm, eps, np.zeros_like(eps), mass_matrix, step_s)
    return eps * max(1.0, ratio / SLOPE_STEP_FRACTION)


def stiffness_ratio(breakaway_Nm, smoothing, viscous, mass_matrix, step_s: float) -> float:
    """h·λ_max(M⁻¹·D), D = diag((F_c+F_s)/ε + b): the friction's damping against the integrator step."""
    D = np.diag(np.asarray(breakaway_Nm) / np.asarray(smoothing) + np.asarray(viscous))
    return float(step_s * np.max(np.abs(np.linalg.eigvals(np.linalg.solve(mass_matrix, D)))))


class JointFriction:
    """The friction law's coefficients per joint (N·m, N·m·s/rad, rad/s) and `torque`; in the
    diagram it runs as `compiled(friction)`."""

    def __init__(self, *, coulomb_Nm, stribeck_Nm, stribeck_velocity_rad_per_s: float, viscous_Nm_s_per_rad,
                 smoothing_rad_per_s):  # fmt: skip
        self._Fc = np.asarray(coulomb_Nm, float)
        n = self._Fc.size
        self._n = n
        self._Fs = np.asarray(stribeck_Nm, float) if len(stribeck_Nm) else np.zeros(n)
        self._b = np.asarray(viscous_Nm_s_per_rad, float) if len(viscous_Nm_s_per_rad) else np.zeros(n)
        self._vs = float(stribeck_velocity_rad_per_s)
        self._eps = np.asarray(smoothing_rad_per_s, float) * np.ones(n)
        # Terms whose coefficients are all zero are left out of the expression.
        self._stribeck, self._viscous = bool(np.any(self._Fs)), bool(np.any(self._b))

    @property
    def size(self) -> int:
        """The number of joints n."""
        return self._n

    def torque(self, v: np.ndarray) -> np.ndarray:
        """τ_f (N·m) at joint velocities v (rad/s)."""
        level = self._Fc + self._Fs * np.exp(-((v / self._vs) ** 2)) if self._stribeck else self._Fc
        tau = -level * np.tanh(v / self._eps)
        return tau - self._b * v if self._viscous else tau


def compiled(friction: JointFriction) -> SymbolicVectorSystem:
    """`friction`'s τ_f as a SymbolicVectorSystem: input the plant state (2n), output τ_f (n, N·m).
    It has one dummy continuous state of zero derivative: Drake asks every leaf of a continuous
    diagram for derivatives, and a SymbolicVectorSystem without dynamics refuses."""
    f, n = friction, friction._n
    x, dummy = MakeVectorVariable(2 * n, "x"), MakeVectorVariable(1, "unused")
    v = x[n:]
    torques = []
    for j in range(n):
        level = f._Fc[j] + f._Fs[j] * exp(-((v[j] / f._vs) ** 2)) if f._stribeck else f._Fc[j]
        tau = -level * tanh(v[j] / f._eps[j])
        torques.append(tau - f._b[j] * v[j] if f._viscous else tau)
    return SymbolicVectorSystem(state=dummy, input=x, dynamics=[0.0 * dummy[0]], output=torques)
