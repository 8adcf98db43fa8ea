"""DriveDynamics: the drives between the servo's torque command and the joints.

Every servo period T (from t = 0) the drive takes the command the servo held over the last
period, delays it by `delay_samples` periods, quantises it (`torque_resolution_Nm`) and tracks
it through a first-order lag (the current loop, time constant τ), solved exactly under the held
target u: τ_out(t) = u + (τ_out(t_i) − u)·exp(−(t − t_i)/τ), so a τ far below the integrator step
is accurate (no stiff state).

* delay 0: the target is the servo's output itself (the command of the current period, no extra
  delay) and the output follows the exact curve within the period (a Python output, evaluated
  at every integrator stage);
* delay k ≥ 1: the target is known at t_i, and the output is a discrete state, the mean of the
  exact curve over the period, u + (τ_out(t_i) − u)·(τ/T)(1 − e^(−T/τ)): the same impulse per
  period as the exact lag, no Python call between samples (what keeps a realistic run cheap).

Discrete state: τ_out at the last sample (n) and the last sample's time (1) (delay 0), or τ_out
at the last sample and the last k commands (oldest first), and the output (delay k ≥ 1). It starts at `initial_torque_Nm` (the servo's
torque at the start: the arm is at rest, its weight held).
"""

import numpy as np
from pydrake.systems.framework import LeafSystem

from kernel_drake.systems.hardware.quantisation import resolution_or_none


class DriveDynamics(LeafSystem):
    """Input `tau_command` (n, N·m); output `tau` (n, N·m), the torque the drives apply."""

    def __init__(self, *, n: int, period_s: float, delay_samples: int = 0, time_constant_s: float = 0.0,
                 torque_resolution_Nm=(), initial_torque_Nm=None):  # fmt: skip
        super().__init__()
        self._n, self._k, self._tc, self._T = n, int(delay_samples), float(time_constant_s), period_s
        self._resolution = resolution_or_none(torque_resolution_Nm)
        self._decay = np.exp(-period_s / self._tc) if self._tc else 0.0  # over one period
        self._mean_weight = self._tc / period_s * (1.0 - self._decay)  # the start's weight in the mean
        tau0 = self.quantise(np.zeros(n) if initial_torque_Nm is None else np.asarray(initial_torque_Nm, float))
        self._tau0 = tau0
        self._command_port = self.DeclareVectorInputPort("tau_command", n)
        if self._k:  # [τ_out at t_i, the last k commands, oldest first]
            self._work = self.DeclareDiscreteState(np.tile(tau0, self._k + 1))
            self._out = self.DeclareDiscreteState(tau0)
            self.DeclareStateOutputPort("tau", self._out)
            self.DeclarePeriodicDiscreteUpdateEvent(period_sec=period_s, offset_sec=0.0, update=self._sample_delayed)
        else:
            self._start = self.DeclareDiscreteState(tau0)
            self._t_last = self.DeclareDiscreteState(np.zeros(1))
            self.DeclareVectorOutputPort("tau", n, self._calc)
            self.DeclarePeriodicDiscreteUpdateEvent(period_sec=period_s, offset_sec=0.0, update=self._sample)

    def quantise(self, tau: np.ndarray) -> np.ndarray:
        """The torques `tau` (N·m) rounded to the actuators' torque resolution (unchanged without one)."""
        return tau if self._resolution is None else self._resolution.quantise(tau)

    def _lagged(self, start, target, elapsed_s: float) -> np.ndarray:
        if self._tc == 0.0:
            return target
        return target + (start - target) * np.exp(-elapsed_s / self._tc)

    # -- delay 0: the exact curve, from the live command ----------------------------------------
    def _calc(self, context, output):
        start = context.get_discrete_state(self._start).get_value()
        elapsed = context.get_time() - context.get_discrete_state(self._t_last).get_value()[0]
        output.SetFromVector(self._lagged(start, self.quantise(self._command_port.Eval(context)), elapsed))

    def _sample(self, context, discrete_state):
        # At t_i the servo's output is still the command of [t_{i-1}, t_i): the target of that period.
        t = context.get_time()
        start = context.get_discrete_state(self._start).get_value()
        elapsed = t - context.get_discrete_state(self._t_last).get_value()[0]
        target = self.quantise(self._command_port.Eval(context))
        discrete_state.set_value(self._start, self._lagged(start, target, elapsed))
        discrete_state.set_value(self._t_last, np.array([t]))

    # -- delay k >= 1: the period's mean, as a state --------------------------------------------
    def _sample_delayed(self, context, discrete_state):
        work = context.get_discrete_state(self._work).get_value()
        out, work = self.step_delayed(work, self._command_port.Eval(context))
        discrete_state.set_value(self._out, out)
        discrete_state.set_value(self._work, work)

    def step_delayed(self, work: np.ndarray, command: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(the period's mean torque, the next work state) from the work state [τ_out(t_i),
        c_(i-k-1) ... c_(i-2)] and the command the servo held until now (delay k >= 1)."""
        n = self._n
        # The command the servo held until now enters; the oldest leaves; the target is k periods old.
        command = self.quantise(command)
        buffer = np.concatenate([work[2 * n :], command]) if self._k > 1 else command
        target = buffer[:n]
        difference = work[:n] - target
        return target + difference * self._mean_weight, np.concatenate([target + difference * self._decay, buffer])
