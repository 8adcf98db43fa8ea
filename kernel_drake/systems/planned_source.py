"""The trajectory source of the planned kernel law: `PlannedTrajectorySource`.

A kernel source (the same anchors, corrections and hold rule as `KernelTrajectorySource`) whose
every new segment runs at the rates of `kernel_drake.kinematics.planned_law.PlannedKernelLaw`:
toward the next waypoint of the widest path to the best reachable posture for the sensed push
(input `wrench_sensor`, 6: torque N·m, force N, sensor frame S, converted to the tool point at the
measured configuration, input `q_measured`).

Besides the anchor and the direction it keeps, in a discrete state `plan` (11) written at each
anchor update, the low-passed push f (3, N, W), the planned direction (3, W) and magnitude (N; 0:
no plan yet), the plan's start sample, the push's rise (N/s: the change of |f| over an anchor,
low-passed alike), the rise the plan was made for (the timed rule's, `kernel.planned.rule`; −1: a
plan made before the rise settled, by the keep rule) and since when (s) the push has been sensed
(−1: it is not): the plan itself is a pure function of these
(`PlannedKernelLaw.plan`), so the source's behaviour is a function of its context. The first
anchor (at q0, before any reading) is at rest. Output `plan` gives the state (logged by a caller
that wants it).
"""

from __future__ import annotations

import numpy as np

from kernel_drake.kinematics.force_aware import tool_wrench_W
from kernel_drake.kinematics.planned_law import PlannedKernelLaw
from kernel_drake.systems.kernel_source import KernelTrajectorySource

PLAN_SIZE = 11  # f (3), direction (3), magnitude, start sample, the push's rise, the planned rise, sensed since


class PlannedTrajectorySource(KernelTrajectorySource):
    """Ports of `KernelTrajectorySource` plus the input `wrench_sensor` (6, S) and the output `plan` (11)."""

    def __init__(self, law: PlannedKernelLaw, **kwargs):
        """`law`: the planned law; `kwargs`: those of `KernelTrajectorySource` (euler integration)."""
        if kwargs.get("integration", "euler") != "euler":
            raise ValueError("the planned law integrates its segments at their anchor (euler)")
        if law.arm.sensor_frame is None:
            raise ValueError(f"{law.arm.model_path.name}: the planned law needs the 'ft_sensor' weld")
        self._pending = None  # the plan of the anchor update under way (set and used within one update)
        super().__init__(law, **kwargs)
        self._wrench_port = self.DeclareVectorInputPort("wrench_sensor", 6)
        plan0 = np.zeros(PLAN_SIZE)
        plan0[7], plan0[9], plan0[10] = law.terms.motion.start, -1.0, -1.0
        self._plan_state = self.DeclareDiscreteState(plan0)
        self.DeclareStateOutputPort("plan", self._plan_state)

    def push_W(self, context) -> np.ndarray:
        """The push's force (N, W) in the current reading, about the tool point."""
        return tool_wrench_W(self._law.arm, self._q_port.Eval(context), self._wrench_port.Eval(context))[3:]

    def _update_anchor(self, context, state):
        """Filter the push, replan if it turned or grew (module docstring), then the anchor update."""
        law, period = self._law, self.update_period_s
        value = context.get_discrete_state(self._plan_state).get_value()
        alpha = period / (law.config.filter_time_constant_s + period)
        f = value[:3] + alpha * (self.push_W(context) - value[:3])
        rise = value[8] + alpha * ((np.linalg.norm(f) - np.linalg.norm(value[:3])) / period - value[8])
        direction, magnitude, start, planned_rise = value[3:6], float(value[6]), int(value[7]), float(value[9])
        now_s, felt = context.get_time(), np.linalg.norm(f) >= law.config.min_force_N
        since_s = (value[10] if value[10] >= 0 else now_s) if felt else -1.0
        settled = felt and now_s - since_s >= law.config.settle_s
        if law.needs_plan((direction, magnitude, planned_rise), f, rise, settled):
            q_d, _ = self.desired(context)
            direction, magnitude, start = f / np.linalg.norm(f), float(np.linalg.norm(f)), law.nearest_sample(q_d)
            planned_rise = max(float(rise), 0.0) if settled else -1.0
        state.get_mutable_discrete_state(self._plan_state).set_value(
            np.concatenate([f, direction, [magnitude, start, rise, planned_rise, since_s]])
        )
        sensed = felt and magnitude > 0
        self._pending = law.plan(start, direction, magnitude, planned_rise, period) if sensed else None
        try:
            super()._update_anchor(context, state)
        finally:
            self._pending = None

    def _self_motion_rates(self, q_a, D, context) -> np.ndarray:
        """ω of the segment from q_a (rad/s): toward the plan's next waypoint, from the current
        segment's rates; at rest for the first anchor (`context` None)."""
        if context is None:
            return np.zeros(self._law.m)
        previous = self.anchor(context).qdot_rad_per_s[self._law.independent]
        return self._law.rates(q_a, D, self._pending, self.update_period_s, previous)
