"""JointEncoders: what the controller knows of the joints — quantised angles and their differences.

Joint-side counts c per revolution: q_m = round(q·c/2π)·2π/c (rad). Velocities are the backward
difference of the counts over the servo period T, q̇_m = (q_m(t_i) − q_m(t_{i−1}))/T (rad/s),
with q_m(t_{i−1}) a discrete state sampled every T from t = 0, starting at q_m(q0) (the arm starts
at rest). The output is a function of the plant state and that state, so the servo, sampling at
t_i, gets the counts of t_i and the difference to those of t_{i−1} (no extra sample of delay).
"""

import numpy as np
from pydrake.systems.framework import LeafSystem


class JointEncoders(LeafSystem):
    """Input `x` (2n, the plant state); output `x_measured` (2n: q_m rad, q̇_m rad/s)."""

    def __init__(self, *, counts_per_revolution, period_s: float, q0):
        super().__init__()
        counts = np.asarray(counts_per_revolution, float)
        n = counts.size
        self._n = n
        self._step = 2.0 * np.pi / counts  # rad per count
        self._period_s = period_s
        self._x_port = self.DeclareVectorInputPort("x", 2 * n)
        self._previous = self.DeclareDiscreteState(self.quantise(np.asarray(q0, float)))
        self.DeclareVectorOutputPort("x_measured", 2 * n, self._calc)
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=period_s, offset_sec=0.0, update=self._sample)

    def quantise(self, q: np.ndarray) -> np.ndarray:
        """Angles (rad) as the encoders read them."""
        return np.round(q / self._step) * self._step

    def _calc(self, context, output):
        q = self.quantise(self._x_port.Eval(context)[: self._n])
        previous = context.get_discrete_state(self._previous).get_value()
        output.SetFromVector(np.concatenate([q, (q - previous) / self._period_s]))

    def _sample(self, context, discrete_state):
        discrete_state.set_value(self._previous, self.quantise(self._x_port.Eval(context)[: self._n]))
