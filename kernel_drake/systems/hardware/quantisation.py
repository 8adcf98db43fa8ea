"""Rounding to a resolution, per component: what the drives' torque command, the F/T reading and
the encoders' counts share (`kernel_drake.systems.hardware.actuators`, `kernel_drake.systems.hardware.sensor_imperfections`,
`kernel_drake.systems.hardware.sampled`, `kernel_drake.systems.hardware.encoders`).

Q(y)_j = round(y_j / s_j)·s_j for a step s_j > 0, y_j itself for s_j = 0. In numpy (`quantise`)
round is numpy's (halves to even); as Drake expressions (`expressions`, `quantiser`) it is
floor(v + 1/2): the same but at exact half steps.
"""

import numpy as np
from pydrake.symbolic import MakeVectorVariable, floor
from pydrake.systems.primitives import SymbolicVectorSystem

from kernel_drake.systems.expressions import memoryless


class Resolution:
    """The steps of a quantiser (one per component, in the signal's unit; 0: not rounded)."""

    def __init__(self, steps):
        self.steps = np.asarray(steps, float)
        self._quantised = self.steps > 0
        self._divisors = np.where(self._quantised, self.steps, 1.0)
        self._all_quantised = bool(np.all(self._quantised))

    def quantise(self, y: np.ndarray) -> np.ndarray:
        """Q(y) in numpy."""
        if self._all_quantised:
            return np.round(y / self._divisors) * self._divisors
        return np.where(self._quantised, np.round(y / self._divisors) * self._divisors, y)

    def expressions(self, u) -> list:
        """Q(u) as Drake expressions of the variables or expressions `u`."""
        return [floor(v / s + 0.5) * s if s > 0 else v for v, s in zip(u, self.steps)]


def resolution_or_none(steps) -> Resolution | None:
    """A `Resolution` of a config's list of steps, None for an empty list (no quantiser)."""
    return Resolution(steps) if len(steps) else None


def quantiser(resolution: Resolution) -> SymbolicVectorSystem:
    """y = Q(u) as a Drake SymbolicVectorSystem (`kernel_drake.systems.expressions.memoryless`)."""
    u = MakeVectorVariable(resolution.steps.size, "u")
    return memoryless(u, resolution.expressions(u))
