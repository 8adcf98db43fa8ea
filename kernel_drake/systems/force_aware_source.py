"""The trajectory sources with the force-aware law's rates: `ForceAwareTrajectorySource` (and,
with the drill's feed, `kernel_drake.systems.feed_source.ForceAwareFeedSource`).

A kernel source (the same anchors — planned, measured, projected —, corrections and hold rule)
whose every new moving segment runs at the rates ω of
`kernel_drake.kinematics.force_aware.ForceAwareKernelLaw.rates`, from the wrench the force sensor measured at
the anchor instant (input `wrench_sensor`, 6: torque N·m, force N, sensor frame S), converted to
the tool point at the measured configuration (input `q_measured`), and within the law's rate
change of the previous segment's rates. The first anchor (at q0, before any reading) is at rest.
Both variants are the base source with one hook, `_self_motion_rates` (`ForceAwareRates`).
"""

import numpy as np

from kernel_drake.kinematics.force_aware import ForceAwareKernelLaw, tool_wrench_W
from kernel_drake.systems.kernel_source import KernelTrajectorySource


class ForceAwareRates:
    """The force-aware sources' share: the checks, the input `wrench_sensor` (6, S) and the hook
    `_self_motion_rates`; mixed in before a kernel source (it calls the hook at every anchor)."""

    @staticmethod
    def check(law: ForceAwareKernelLaw, kwargs: dict) -> None:
        """Not midpoint integration (its predicted midpoint needs the segment's rates before they
        are known); an arm with the force sensor."""
        if kwargs.get("integration", "euler") != "euler":
            raise ValueError("the force-aware law integrates its segments at their anchor (euler)")
        if law.arm.sensor_frame is None:
            raise ValueError(f"{law.arm.model_path.name}: the force-aware law needs the 'ft_sensor' weld")

    def _declare_wrench_input(self) -> None:
        self._wrench_port = self.DeclareVectorInputPort("wrench_sensor", 6)

    def tool_wrench(self, context) -> np.ndarray:
        """F_T (torque N·m, force N; about the tool point, in W) from the current reading."""
        return tool_wrench_W(self._law.arm, self._q_port.Eval(context), self._wrench_port.Eval(context))

    def _self_motion_rates(self, q_a, D, context) -> np.ndarray:
        """ω of the segment from q_a (rad/s): the law's, under the reading at the anchor instant,
        from the current segment's rates; at rest for the first anchor (`context` None)."""
        if context is None:
            return np.zeros(self._law.m)
        previous = self._self_motion_qdot(self.anchor(context))[self._law.independent]
        return self._law.rates(q_a, D, self.tool_wrench(context), self.update_period_s, previous)

    def _self_motion_qdot(self, anchor) -> np.ndarray:
        """The self-motion part D·ω of an anchor's joint rates (rad/s): all of them here."""
        return anchor.qdot_rad_per_s


class ForceAwareTrajectorySource(ForceAwareRates, KernelTrajectorySource):
    """Ports of `KernelTrajectorySource` plus the input `wrench_sensor` (6, S)."""

    def __init__(self, law: ForceAwareKernelLaw, **kwargs):
        """`law`: the force-aware law; `kwargs`: those of `KernelTrajectorySource` (euler integration)."""
        self.check(law, kwargs)
        super().__init__(law, **kwargs)
        self._declare_wrench_input()
