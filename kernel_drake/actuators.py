"""DriveDynamics: the drives between the servo's torque command and the joints.

Every servo period T (from t = 0) the drive takes the command the servo held over the last
period, delays it by `delay_samples` periods, quantises it (`torque_resolution_Nm`) and tracks
it through a first-order lag (the current loop, time constant τ). The lag is solved exactly
under the held target u: τ_out(t) = u + (τ_out(t_i) − u)·exp(−(t − t_i)/τ), so τ far below the
integrator step is accurate (no stiff state). With delay 0 the target is the servo's output
itself (the command of the current period, no extra delay).

Discrete state: τ_out at the last sample (n), the last sample's time (1) and the last
`delay_samples` commands (oldest first). It starts at `initial_torque_Nm` (the servo's torque at
the start: the arm is at rest, its weight held).
"""

import numpy as np
from pydrake.systems.framework import LeafSystem


class DriveDynamics(LeafSystem):
    """Input `tau_command` (n, N·m); output `tau` (n, N·m), the torque the drives apply."""

    def __init__(self, *, n: int, period_s: float, delay_samples: int = 0, time_constant_s: float = 0.0,
                 torque_resolution_Nm=(), initial_torque_Nm=None):  # fmt: skip
        super().__init__()
        self._n, self._k, self._tc = n, int(delay_samples), float(time_constant_s)
        self._resolution = np.asarray(torque_resolution_Nm, float) if len(torque_resolution_Nm) else None
        tau0 = self.quantise(np.zeros(n) if initial_torque_Nm is None else np.asarray(initial_torque_Nm, float))
        self._command_port = self.DeclareVectorInputPort("tau_command", n)
        self._start = self.DeclareDiscreteState(tau0)
        self._t_last = self.DeclareDiscreteState(np.zeros(1))
        self._buffer = self.DeclareDiscreteState(np.tile(tau0, self._k)) if self._k else None
        self.DeclareVectorOutputPort("tau", n, self._calc)
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=period_s, offset_sec=0.0, update=self._sample)

    def quantise(self, tau: np.ndarray) -> np.ndarray:
        if self._resolution is None:
            return tau
        steps = np.where(self._resolution > 0, self._resolution, 1.0)
        return np.where(self._resolution > 0, np.round(tau / steps) * steps, tau)

    def _target(self, context) -> np.ndarray:
        """The held, delayed, quantised command of the current period."""
        if self._k:
            return context.get_discrete_state(self._buffer).get_value()[: self._n]
        return self.quantise(self._command_port.Eval(context))

    def _lagged(self, start, target, elapsed_s: float) -> np.ndarray:
        if self._tc == 0.0:
            return target
        return target + (start - target) * np.exp(-elapsed_s / self._tc)

    def _calc(self, context, output):
        start = context.get_discrete_state(self._start).get_value()
        elapsed = context.get_time() - context.get_discrete_state(self._t_last).get_value()[0]
        output.SetFromVector(self._lagged(start, self._target(context), elapsed))

    def _sample(self, context, discrete_state):
        # At t_i the servo's output is still the command of [t_{i-1}, t_i): it enters the buffer.
        t = context.get_time()
        start = context.get_discrete_state(self._start).get_value()
        elapsed = t - context.get_discrete_state(self._t_last).get_value()[0]
        previous_target = self._target(context)
        discrete_state.set_value(self._start, self._lagged(start, previous_target, elapsed))
        discrete_state.set_value(self._t_last, np.array([t]))
        if self._k:
            buffer = context.get_discrete_state(self._buffer).get_value()
            command = self.quantise(self._command_port.Eval(context))
            discrete_state.set_value(self._buffer, np.concatenate([buffer[self._n :], command]))
