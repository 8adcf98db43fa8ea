"""Joint encoders: what the controller knows of the joints — quantised angles and their differences.

Joint-side counts c per revolution: q_m = round(q·c/2π)·2π/c (rad). Velocities are the backward
difference of the counts over the servo period T, q̇_m = (q_m(t_i) − q_m(t_{i−1}))/T (rad/s),
with q(t_{i−1}) held by a Drake `ZeroOrderHold` that samples the plant state every T from t = 0
(`add_encoders`); at t = 0, before any sample, q̇_m = 0 (the arm starts at rest). All of it runs
in C++ (a `SymbolicVectorSystem`, `compiled`): no Python call per sample. The output is a
function of the plant state and that hold, so the servo, sampling at t_i, gets the counts of t_i
and the difference to those of t_{i−1} (no extra sample of delay).
"""

import numpy as np
from pydrake.symbolic import MakeVectorVariable, Variable, if_then_else
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Multiplexer, SymbolicVectorSystem, ZeroOrderHold

from kernel_drake.systems.hardware.quantisation import Resolution


def compiled(*, counts_per_revolution, period_s: float) -> SymbolicVectorSystem:
    """The encoders as a Drake SymbolicVectorSystem (C++, no Python call per sample): input
    [x (2n), x held at the last sample (2n)], output `x_measured` (2n). round(y) is floor(y + 1/2)
    (the same but at exact half counts); one dummy continuous state of zero derivative (Drake asks
    every leaf of a continuous diagram for derivatives, a SymbolicVectorSystem without dynamics refuses)."""
    counts = Resolution(2.0 * np.pi / np.asarray(counts_per_revolution, float))
    n = counts.steps.size
    t, u, dummy = Variable("t"), MakeVectorVariable(4 * n, "u"), MakeVectorVariable(1, "unused")
    q, previous = counts.expressions(u[:n]), counts.expressions(u[2 * n : 3 * n])
    v = [if_then_else(t > 0.0, (q[j] - previous[j]) / period_s, 0.0 * u[j]) for j in range(n)]
    return SymbolicVectorSystem(time=t, state=dummy, input=u, dynamics=[0.0 * dummy[0]], output=q + v)


def add_encoders(*, builder: DiagramBuilder, state, counts_per_revolution, period_s: float):
    """The encoders on the plant `state` port (`compiled`), named "hardware.encoders", with the hold
    of the state at the last sample ("hardware.encoders.hold", sampled every `period_s` from t = 0)."""
    encoders = builder.AddNamedSystem(
        "hardware.encoders", compiled(counts_per_revolution=counts_per_revolution, period_s=period_s)
    )
    n = len(counts_per_revolution)
    join = builder.AddNamedSystem("hardware.encoders.join", Multiplexer([2 * n, 2 * n]))
    hold = builder.AddNamedSystem("hardware.encoders.hold", ZeroOrderHold(period_s, 2 * n))
    builder.Connect(state, hold.get_input_port())
    builder.Connect(state, join.get_input_port(0))
    builder.Connect(hold.get_output_port(), join.get_input_port(1))
    builder.Connect(join.get_output_port(), encoders.get_input_port())
    return encoders
