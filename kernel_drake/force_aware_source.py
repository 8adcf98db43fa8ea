"""ForceAwareTrajectorySource: the kernel trajectories with the force-aware law's rates.

A `KernelTrajectorySource` (the same anchors — planned, measured, projected —, corrections and
hold rule) whose every new moving segment runs at the rates ω of
`kernel_drake.force_aware.ForceAwareKernelLaw.rates`, from the wrench the force sensor measured
at the anchor instant (input `wrench_sensor`, 6: torque N·m, force N, sensor frame S), converted
to the tool point at the measured configuration (input `q_measured`). The first anchor (at q0,
before any reading) is at rest.
"""

import numpy as np

from kernel_drake.force_aware import ForceAwareKernelLaw, tool_wrench_W
from kernel_drake.kernel_law import HoldReason
from kernel_drake.kernel_source import KernelTrajectorySource


class ForceAwareTrajectorySource(KernelTrajectorySource):
    """Ports of `KernelTrajectorySource` plus the input `wrench_sensor` (6, S)."""

    def __init__(self, law: ForceAwareKernelLaw, **kwargs):
        """`law`: the force-aware law; `kwargs`: those of `KernelTrajectorySource` (not midpoint
        integration: its predicted midpoint needs the segment's rates before they are known)."""
        if kwargs.get("integration", "euler") != "euler":
            raise ValueError("the force-aware law integrates its segments at their anchor (euler)")
        if law.arm.sensor_frame is None:
            raise ValueError(f"{law.arm.model_path.name}: the force-aware law needs the 'ft_sensor' weld")
        super().__init__(law, **kwargs)
        self._period_s = kwargs.get("period_s", 0.0)
        self._wrench_port = self.DeclareVectorInputPort("wrench_sensor", 6)

    def tool_wrench(self, context) -> np.ndarray:
        """F_T (torque N·m, force N; about the tool point, in W) from the current reading."""
        return tool_wrench_W(self._law.arm, self._q_port.Eval(context), self._wrench_port.Eval(context))

    def _next_anchor(self, context):
        update = super()._next_anchor(context)
        if update is None or update[0].status != HoldReason.MOVING:
            return update
        a, D = update
        omega = self._law.rates(a.q_rad, D, self.tool_wrench(context), self._period_s)
        return self._law.anchor(a.q_rad, a.t_s, a.count, a.status, D, (a.sigma_min, a.kernel_dimension), omega), D
