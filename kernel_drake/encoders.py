"""JointEncoders: what the controller knows of the joints — quantised angles and their differences.

Joint-side counts c per revolution: q_m = round(q·c/2π)·2π/c (rad). Velocities are the backward
difference of the counts over the servo period T, q̇_m = (q_m(t_i) − q_m(t_{i−1}))/T (rad/s),
with q_m(t_{i−1}) held by a Drake `ZeroOrderHold` (C++) that samples the encoders' own angles
every T from t = 0 (`add_encoders`); at t = 0, before any sample, q̇_m = 0 (the arm starts at
rest). The output is a function of the plant state and that hold, so the servo, sampling at t_i,
gets the counts of t_i and the difference to those of t_{i−1} (no extra sample of delay).
"""

import numpy as np
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import Demultiplexer, ZeroOrderHold


class JointEncoders(LeafSystem):
    """Inputs `x` (2n, the plant state) and `q_previous` (n, rad: the counts of the last sample);
    output `x_measured` (2n: q_m rad, q̇_m rad/s)."""

    def __init__(self, *, counts_per_revolution, period_s: float):
        super().__init__()
        counts = np.asarray(counts_per_revolution, float)
        n = counts.size
        self._n = n
        self._step = 2.0 * np.pi / counts  # rad per count
        self._period_s = period_s
        self._x_port = self.DeclareVectorInputPort("x", 2 * n)
        self._previous_port = self.DeclareVectorInputPort("q_previous", n)
        self.DeclareVectorOutputPort("x_measured", 2 * n, self._calc)

    def quantise(self, q: np.ndarray) -> np.ndarray:
        """Angles (rad) as the encoders read them."""
        return np.round(q / self._step) * self._step

    def _calc(self, context, output):
        q = self.quantise(self._x_port.Eval(context)[: self._n])
        if context.get_time() == 0.0:  # no sample before the start: at rest
            output.SetFromVector(np.concatenate([q, np.zeros(self._n)]))
            return
        output.SetFromVector(np.concatenate([q, (q - self._previous_port.Eval(context)) / self._period_s]))


def add_encoders(*, builder: DiagramBuilder, state, counts_per_revolution, period_s: float) -> JointEncoders:
    """The encoders on the plant `state` port, named "hardware.encoders", with their hold of the
    last sample's counts ("hardware.encoders.hold", sampled every `period_s` from t = 0)."""
    encoders = builder.AddNamedSystem(
        "hardware.encoders", JointEncoders(counts_per_revolution=counts_per_revolution, period_s=period_s)
    )
    n = len(counts_per_revolution)
    split = builder.AddNamedSystem("hardware.encoders.split", Demultiplexer([n, n]))
    hold = builder.AddNamedSystem("hardware.encoders.hold", ZeroOrderHold(period_s, n))
    builder.Connect(state, encoders.GetInputPort("x"))
    builder.Connect(encoders.get_output_port(), split.get_input_port())
    builder.Connect(split.get_output_port(0), hold.get_input_port())
    builder.Connect(hold.get_output_port(), encoders.GetInputPort("q_previous"))
    return encoders
