"""Drilling resistance: a layered block (e.g. cortical – cancellous – cortical bone) pushing back
on a twist drill held by the arm, as `ExternallyAppliedSpatialForce` at the tool point.

**Geometry.** The hole's axis is the tool frame's x axis at the start, a_W (unit, world), through
the start tool point p0; the block's surface is `standoff_m` ahead of it, p_s = p0 + standoff·a_W.
The tip's depth is d = (p_WT(q) − p_s)·a_W (m, < 0 before the surface); the layers follow each
other from the surface (layer i spans [z_i, z_i + thickness_i]).

**The cutting law** (the specific-cutting-energy form of Wiggins & Malkin 1976, "Drilling of
bone", J. Biomech. 9:553-559, who found thrust and specific energy to be power functions of the
feed; the same form underlies Lee, Gozen & Ozdoganlar 2012, "Modeling and experimentation of
bone drilling forces", J. Biomech. 45:1076-1083, and the review of Pandey & Panda 2013,
"Drilling of bone: a comprehensive review", J. Clin. Orthop. Trauma 4:15-30). With the feed per
revolution f = v_feed / (rpm/60) (m/rev) and the drill diameter D (m), in material i:

    thrust   F_i = k_i · D · (f / f_ref)^a                       (N; f_ref = 0.1 mm/rev)
    torque   M_i = u_i · f · D² / 8                               (N·m; u_i the specific cutting
                                                                   energy, J/m³: the power balance
                                                                   M·ω = u·(πD²/4)·v_feed)

At a layer boundary (entry, exit, breakthrough) the drill's conical point (height
h_p = (D/2)/tan(point_angle/2)) engages gradually: each material's share is the fraction of the
point's axial extent [h − h_p, h] inside it.

**The cutting front** (state): the law is quasi-static in the feed velocity, which, fed back
from the plant as a damper (dF/dv = a·F/v, ~10⁴ N·s/m) would make the closed loop stiff. The
model instead keeps the hole's bottom h (m, discrete state, updated every Δt, the servo's
period): the drill presses on it through a contact stiffness k_c, thrust F = k_c·max(0, d − h),
and at each update t_k the bottom's advance Δh over the coming interval is the one the law gives
for the thrust at its end, k_c·(d̂ − h_k − Δh) = F_law(f = Δh/(Δt·rpm/60), h_k + Δh), with
d̂ = 2d_k − d_{k−1} the tip's depth predicted one interval ahead, solved by bisection (implicit
Euler: stable at any k_c); between updates the bottom moves on at that rate (h = h_k +
(t − t_k)·Δh/Δt). In a steady feed Δh/Δt = ḋ and the thrust is the law's at the tip's feed
(`tests/test_drilling.py` checks it per layer); past the last layer there is nothing to cut and
the thrust falls to zero over the point's height (breakthrough).

**The lateral force** (a stated model, not from the literature): material inhomogeneity under the
two cutting lips pushes the tip sideways by ε_i·F along `lateral_direction` (world, made
perpendicular to a_W); ε_cortical = 0.05, ε_cancellous = 0.10 (trabecular bone is the less
homogeneous). The thrust acts along the drill's *current* axis, so a tilted drill also gets
F·sin(tilt) sideways in the hole's frame.

Constants (named materials; `material: explicit` gives k, u, ε per layer):

| material   | k (N/m)  | u (J/m³) | ε    | thrust at D 2.5 mm, 1 mm/s, 1000 rpm |
|------------|----------|----------|------|--------------------------------------|
| cortical   | 16 000   | 2.5e8    | 0.05 | 29.4 N, torque 11.7 N·mm             |
| cancellous | 2 700    | 5.0e7    | 0.10 | 5.0 N, torque 2.3 N·mm               |

Sources of the magnitudes (as we read them; the references are cited from memory, not checked
against the papers here): thrust of tens of newtons in cortical bone at feeds of order 1 mm/s
and 1000-2000 rpm with drills of 2.5-3.2 mm (the experiments reviewed by Pandey & Panda 2013;
Lee et al. 2012), several times less in cancellous bone; torques of order 10 N·mm (Wiggins &
Malkin 1976). The exponent a = 0.6 (sub-linear growth of thrust with feed, Wiggins & Malkin 1976;
Pandey & Panda 2013) is a chosen representative value; k and u are chosen inside the reported
ranges to give those thrusts and torques, not fitted to one data set.
"""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.systems.framework import BasicVector, LeafSystem

from kernel_drake.systems.drilling_config import MATERIALS as MATERIALS
from kernel_drake.systems.drilling_config import DrillingConfig
from kernel_drake.systems.drilling_config import LayerConfig as LayerConfig
from kernel_drake.systems.drilling_config import validate_drilling as validate_drilling

F_REF_M_PER_REV = 1e-4  # the law's reference feed per revolution (0.1 mm/rev)
BISECTION_STEPS = 40  # of the front's implicit step (resolves Δh to 2⁻⁴⁰ of the gap)
# Columns of the `drilling` output (and log): depth d, front h (m), thrust F (N), torque M (N·m),
# lateral force (N), feed per revolution (m/rev), index of the layer under the front (−1: outside),
# the force on the drill in W (N).
COLUMNS = ("depth_m", "front_m", "thrust_N", "torque_Nm", "lateral_N", "feed_m_per_rev", "layer",
           "force_x_N", "force_y_N", "force_z_N")  # fmt: skip


def lateral_unit_W(config: DrillingConfig, axis_W) -> np.ndarray:
    """`lateral_direction` made perpendicular to the hole axis (unit; any perpendicular if parallel)."""
    u = np.asarray(config.lateral_direction, float)
    u = u - (u @ axis_W) * axis_W
    if np.linalg.norm(u) < 1e-9:
        u = np.cross(axis_W, [1.0, 0.0, 0.0] if abs(axis_W[0]) < 0.9 else [0.0, 1.0, 0.0])
    return u / np.linalg.norm(u)


class CuttingLaw:
    """The thrust/torque law of the module docstring over the scenario's layers."""

    def __init__(self, config: DrillingConfig):
        self.config = config
        self.D, self.a = config.diameter_m, config.feed_exponent
        self.rev_per_s = config.spindle_rpm / 60.0
        self.h_p = config.point_height_m()
        c = np.array([layer.constants() for layer in config.layers])
        self.k, self.u, self.eps = c[:, 0], c[:, 1], c[:, 2]
        tops = np.concatenate([[0.0], np.cumsum([layer.thickness_m for layer in config.layers])])
        self.top_m, self.bottom_m = tops[:-1], tops[1:]

    def shares(self, h_m: float) -> np.ndarray:
        """Each layer's share of the drill point's axial extent [h − h_p, h] (0 to 1)."""
        overlap = np.minimum(self.bottom_m, h_m) - np.maximum(self.top_m, h_m - self.h_p)
        return np.clip(overlap, 0.0, None) / self.h_p

    def layer(self, h_m: float) -> int:
        """The layer the front is in (−1 outside the block)."""
        inside = np.nonzero((self.top_m <= h_m) & (h_m < self.bottom_m))[0]
        return int(inside[0]) if inside.size else -1

    def thrust_N(self, f_m_per_rev: float, h_m: float) -> float:
        """F = Σ shareᵢ·kᵢ·D·(f/f_ref)^a at the front h."""
        return float(self.shares(h_m) @ self.k) * self.D * (max(f_m_per_rev, 0.0) / F_REF_M_PER_REV) ** self.a

    def torque_Nm(self, f_m_per_rev: float, h_m: float) -> float:
        """M = Σ shareᵢ·uᵢ·f·D²/8 at the front h."""
        return float(self.shares(h_m) @ self.u) * max(f_m_per_rev, 0.0) * self.D**2 / 8.0

    def front_step_m(self, d_m: float, h_m: float, k_c: float, dt_s: float) -> float:
        """Δh ∈ [0, d − h]: the implicit step of the cutting front over dt_s (module docstring)."""
        gap = d_m - h_m
        if gap <= 0.0:
            return 0.0
        lo, hi = 0.0, gap  # residual k_c·(gap − Δh) − F_law(Δh) is ≥ 0 at lo, ≤ 0 at hi
        per_rev = 1.0 / (dt_s * self.rev_per_s)
        for _ in range(BISECTION_STEPS):
            mid = 0.5 * (lo + hi)
            if k_c * (gap - mid) > self.thrust_N(mid * per_rev, h_m + mid):
                lo = mid
            else:
                hi = mid
        return 0.5 * (lo + hi)


class DrillingResistance(LeafSystem):
    """The drill in the layered block. Input `x` (2n: the plant state; q rad); discrete state: the
    cutting front h (m, depth of the hole's bottom) and the last step's feed per revolution f
    (m/rev), updated every `update_period_s`; outputs `spatial_forces` (one
    ExternallyAppliedSpatialForce on the tool's body at the tool point: thrust −F·x_T, lateral
    force, cutting torque −M·x_T; world frame) and `drilling` (`COLUMNS`)."""

    def __init__(self, arm, config: DrillingConfig, X_start, *, update_period_s: float = 0.001):
        """`arm`: the plant's `Arm`; `config`: the scenario's drilling section; `X_start`: the tool
        pose at the start (its x axis is the hole's axis)."""
        super().__init__()
        self._arm, self._law = arm, CuttingLaw(config)
        # Scratch for forward kinematics. Reading the plant's body_poses output port instead gives
        # bit-identical logs but is slower: its Eval copies 10 RigidTransforms into a Python list
        # (4.3 vs 3.3 us per tool pose; drill_kernel 3 % longer), so we keep the scratch context.
        self._context = arm.plant.CreateDefaultContext()
        self._k_c, self._dt = config.contact_stiffness_N_per_m, update_period_s
        self.axis_W = X_start.rotation().col(0).copy()
        self.surface_W = X_start.translation() + config.standoff_m * self.axis_W
        self._lateral_W = lateral_unit_W(config, self.axis_W)
        self._body_index = arm.last_body.index()
        self._p_BT = arm.tool_frame.GetFixedPoseInBodyFrame().translation()
        self._x_port = self.DeclareVectorInputPort("x", 2 * arm.n)
        # [h_k m, Δh/Δt m/s, t_k s, d_k m]: the front at the last update, its rate, that update's
        # time and the tip's depth then.
        self._front = self.DeclareDiscreteState([0.0, 0.0, 0.0, -config.standoff_m])
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=update_period_s, offset_sec=0.0, update=self._advance)
        on = {self._x_port.ticket(), self.xd_ticket(), self.time_ticket()}
        self.DeclareAbstractOutputPort(
            "spatial_forces",
            lambda: AbstractValue.Make([ExternallyAppliedSpatialForce()]),
            self._calc_spatial_forces,
            prerequisites_of_calc=on,
        )
        self.DeclareVectorOutputPort("drilling", len(COLUMNS), self._calc_drilling, prerequisites_of_calc=on)

    @property
    def law(self) -> CuttingLaw:
        return self._law

    def _tool(self, context):
        """(depth d m, tool x axis in W) at the context's plant state."""
        self._arm.plant.SetPositions(self._context, *self._arm.instance_args, self._x_port.Eval(context)[: self._arm.n])
        X_WT = self._arm.tool_frame.CalcPoseInWorld(self._context)
        return float((X_WT.translation() - self.surface_W) @ self.axis_W), X_WT.rotation().matrix()[:, 0]

    def _front_now(self, context) -> tuple[float, float]:
        """(h m, Δh/Δt m/s): the front at the context's time, moving on at the last update's rate."""
        h_k, rate, t_k, _ = context.get_discrete_state(self._front).get_value()
        return h_k + rate * min(context.get_time() - t_k, self._dt), rate

    def _advance(self, context, discrete_state):
        h, _ = self._front_now(context)
        d, _ = self._tool(context)
        d_previous = context.get_discrete_state(self._front).GetAtIndex(3)
        step = self._law.front_step_m(2.0 * d - d_previous, h, self._k_c, self._dt)
        discrete_state.get_mutable_vector(self._front).SetFromVector([h, step / self._dt, context.get_time(), d])

    def _loads(self, context):
        """(thrust F N, torque M N·m, lateral N, f m/rev, d m, h m, x_T) at the context."""
        law = self._law
        h, rate = self._front_now(context)
        d, x_T = self._tool(context)
        F = self._k_c * max(0.0, d - h)
        shares = law.shares(h)
        weight = float(shares @ law.k)
        lateral = F * float(shares @ (law.k * law.eps)) / weight if weight > 0 else 0.0
        f = rate / law.rev_per_s
        return F, law.torque_Nm(f, h), lateral, f, d, h, x_T

    def _calc_spatial_forces(self, context, output):
        F, M, lateral, _, _, _, x_T = self._loads(context)
        force = ExternallyAppliedSpatialForce()
        force.body_index = self._body_index
        force.p_BoBq_B = self._p_BT
        force.F_Bq_W = SpatialForce(-M * x_T, -F * x_T + lateral * self._lateral_W)
        output.set_value([force])

    def _calc_drilling(self, context, output: BasicVector):
        F, M, lateral, f, d, h, x_T = self._loads(context)
        output.SetFromVector([d, h, F, M, lateral, f, self._law.layer(h), *(-F * x_T + lateral * self._lateral_W)])
