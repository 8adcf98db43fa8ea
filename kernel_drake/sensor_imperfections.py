"""SensorImperfections: what a real 6-axis strain-gauge sensor adds to `ForceSensorModel`'s reading.

Between the sensor model (bias, noise, low-pass, range, faults: `kernel_drake.force_sensor`)
and the servo, every sensor period T (from t = 0):

    d_i = d_{i−1} + σ_d·√T·w_i                 bias drift, a seeded random walk (starts at 0)
    r_i = reading_i + d_i + σ_n·n_i             white noise of the electronics (seeded)
    out = Q(r_{i−k})                            k = `latency_samples`; Q rounds to `resolution`

(six components: torque N·m, force N, sensor frame; w, n unit Gaussian from a Drake
`RandomSource` wired to `noise`, seeded by the scenario's `random_seed`). The sensor model's
reading is itself a sample held from t_i, so at t_i this system sees the reading of t_{i−1}:
it keeps the last k + 1 readings and, at latency k, outputs the one sampled k periods before the
current one (k = 0: the current reading itself). Output before any reading: zero (tared, at rest).
"""

import numpy as np
from pydrake.systems.framework import LeafSystem


class SensorImperfections(LeafSystem):
    """Inputs `wrench` (6, from the sensor model) and, with drift or noise, `noise` (12, unit
    Gaussian: drift then noise); output `wrench_sensor` (6: torque N·m, force N, in S)."""

    def __init__(self, *, period_s: float, latency_samples: int = 0, bias_drift_per_sqrt_s=(), noise_std=(),
                 resolution=()):  # fmt: skip
        super().__init__()
        self._k = int(latency_samples)
        self._drift = np.asarray(bias_drift_per_sqrt_s, float) * np.sqrt(period_s) if len(bias_drift_per_sqrt_s) \
            else np.zeros(6)  # fmt: skip
        self._noise = np.asarray(noise_std, float) if len(noise_std) else np.zeros(6)
        self._resolution = np.asarray(resolution, float) if len(resolution) else None
        self._random = bool(np.any(self._drift) or np.any(self._noise))
        self._wrench_port = self.DeclareVectorInputPort("wrench", 6)
        self._noise_port = self.DeclareVectorInputPort("noise", 12) if self._random else None
        self._bias = self.DeclareDiscreteState(6)  # the drift d_i
        # r_{i-k} ... r_{i-1}: the readings of the last k periods, oldest first.
        self._history = self.DeclareDiscreteState(6 * self._k) if self._k else None
        self.DeclareVectorOutputPort("wrench_sensor", 6, self._calc)
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=period_s, offset_sec=0.0, update=self._sample)
        self._noise_state = self.DeclareDiscreteState(6)  # σ_n·n_i of the current period

    def quantise(self, wrench: np.ndarray) -> np.ndarray:
        if self._resolution is None:
            return wrench
        steps = np.where(self._resolution > 0, self._resolution, 1.0)
        return np.where(self._resolution > 0, np.round(wrench / steps) * steps, wrench)

    def _current(self, context) -> np.ndarray:
        """r of the current period: the sensor model's reading with this period's drift and noise."""
        extra = context.get_discrete_state(self._bias).get_value() + context.get_discrete_state(
            self._noise_state).get_value()  # fmt: skip
        return self._wrench_port.Eval(context) + extra

    def _calc(self, context, output):
        reading = context.get_discrete_state(self._history).get_value()[:6] if self._k else self._current(context)
        output.SetFromVector(self.quantise(reading))

    def _sample(self, context, discrete_state):
        if self._k:  # the reading of the period that ends now enters the history
            history = context.get_discrete_state(self._history).get_value()
            discrete_state.set_value(self._history, np.concatenate([history[6:], self._current(context)]))
        if self._random:
            w = self._noise_port.Eval(context)
            bias = context.get_discrete_state(self._bias).get_value()
            discrete_state.set_value(self._bias, bias + self._drift * w[:6])
            discrete_state.set_value(self._noise_state, self._noise * w[6:])
