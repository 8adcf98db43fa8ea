"""SensorImperfections: what a real 6-axis strain-gauge sensor adds to `ForceSensorModel`'s reading.

Between the sensor model (bias, noise, low-pass, range, faults: `kernel_drake.systems.force_sensor`)
and the servo, every sensor period T (from t = 0):

    d_i = d_{i−1} + σ_d·√T·w_i                 bias drift, a seeded random walk (starts at 0)
    r_i = reading_i + d_i + σ_n·n_i             white noise of the electronics (seeded)
    out = Q(r_{i−k})                            k = `latency_samples`; Q rounds to `resolution`

(six components: torque N·m, force N, sensor frame; w, n unit Gaussian from a Drake
`RandomSource` wired to `noise`, seeded by the scenario's `random_seed`). The sensor model's
reading is itself a sample held from t_i, so at t_i this system sees the reading of t_{i−1}:
it keeps the last k readings and, at latency k, outputs the one sampled k periods before the
current one (k = 0: the current reading itself, a Python output; k ≥ 1: a discrete state, no
Python call between samples). Output before any reading: zero (tared, at rest).
"""

import numpy as np
from pydrake.systems.framework import LeafSystem

from kernel_drake.systems.hardware.quantisation import resolution_or_none


class SensorImperfections(LeafSystem):
    """Inputs `wrench` (6, from the sensor model) and, with drift or noise, `noise` (12, unit
    Gaussian: drift then noise); output `wrench_sensor` (6: torque N·m, force N, in S)."""

    def __init__(self, *, period_s: float, latency_samples: int = 0, bias_drift_per_sqrt_s=(), noise_std=(),
                 resolution=()):  # fmt: skip
        super().__init__()
        self._k = int(latency_samples)
        drift = np.asarray(bias_drift_per_sqrt_s, float) * np.sqrt(period_s) if len(bias_drift_per_sqrt_s) else 0.0
        noise = np.asarray(noise_std, float) if len(noise_std) else 0.0
        self._scale = np.concatenate([np.zeros(6) + drift, np.zeros(6) + noise])  # of w, n
        self._resolution = resolution_or_none(resolution)
        self._random = bool(np.any(self._scale))
        self._wrench_port = self.DeclareVectorInputPort("wrench", 6)
        self._noise_port = self.DeclareVectorInputPort("noise", 12) if self._random else None
        # [d_i, σ_n·n_i, r_{i-k} ... r_{i-1}]: the drift, this period's noise, the last k readings.
        self._work = self.DeclareDiscreteState(12 + 6 * self._k)
        if self._k:
            self._out = self.DeclareDiscreteState(6)
            self.DeclareStateOutputPort("wrench_sensor", self._out)
        else:
            self.DeclareVectorOutputPort("wrench_sensor", 6, self._calc)
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=period_s, offset_sec=0.0, update=self._sample)

    def quantise(self, wrench: np.ndarray) -> np.ndarray:
        """The wrench (torque N·m, force N, in S) rounded to the sensor's resolution (unchanged without one)."""
        return wrench if self._resolution is None else self._resolution.quantise(wrench)

    def _calc(self, context, output):
        work = context.get_discrete_state(self._work).get_value()
        output.SetFromVector(self.quantise(self._wrench_port.Eval(context) + work[:6] + work[6:12]))

    def _sample(self, context, discrete_state):
        work = context.get_discrete_state(self._work).get_value()
        step = self.scaled(self._noise_port.Eval(context)) if self._random else None
        out, work = self.step(work, self._wrench_port.Eval(context), step)
        if self._k:
            discrete_state.set_value(self._out, out)
        discrete_state.set_value(self._work, work)

    def scaled(self, noise: np.ndarray) -> np.ndarray:
        """The drift's step and the white noise (12) from unit Gaussian draws (12, or rows of them)."""
        return self._scale * noise

    def step(self, work: np.ndarray, wrench: np.ndarray, step) -> tuple:
        """(the reading the servo gets from now on, or None at latency 0; the next work state) from
        the work state, the sensor model's reading `wrench` and `scaled` draws `step` (or None)."""
        work = work.copy()
        out = None
        if self._k:  # the reading of the period that ends now enters the history; the oldest is out
            reading = wrench + work[:6] + work[6:12]
            work[12:] = np.concatenate([work[18:], reading])
            out = self.quantise(work[12:18])
        if self._random:
            work[:6] += step[:6]
            work[6:12] = step[6:]
        return out, work
