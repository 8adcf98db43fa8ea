"""A push on the last link as a scenario states it (`pushes[i]`): direction, trapezoidal profile,
point. Data, their checks and the force they give at a time; importable without pydrake."""

import math
from dataclasses import dataclass, field

import numpy as np

from kernel_drake.config import scenario_choice, scenario_error, scenario_number, scenario_numbers

DIRECTIONS_W = {"frontal": (-1.0, 0.0, 0.0), "below": (0.0, 0.0, 1.0), "left": (0.0, -1.0, 0.0)}
PUSH_DIRECTIONS = (*DIRECTIONS_W, "vector")
MIN_DIRECTION_NORM = 1e-9  # a push's `vector` is normalised: shorter ones are numerically no direction


@dataclass
class PushConfig:
    """A push on the last link: a trapezoidal force profile along a fixed world direction."""

    direction: str = "frontal"  # frontal (-x), below (+z), left (-y), or vector
    vector: list[float] = field(default_factory=list)  # world direction when direction = vector
    peak_N: float = 10.0
    start_s: float = 0.5
    rise_s: float = 0.3
    hold_s: float = 1.5
    fall_s: float = 0.3
    point_m: list[float] = field(default_factory=lambda: [0.1, 0.0, 0.0])  # in the last link's frame

    def validate(self, name: str) -> None:
        """Check every field of the push `name` (e.g. `pushes[0]`); raises ScenarioError naming the field."""
        scenario_choice(f"{name}.direction", self.direction, PUSH_DIRECTIONS)
        if self.direction == "vector":
            scenario_numbers(f"{name}.vector", self.vector, length=3)
            if math.hypot(*self.vector) < MIN_DIRECTION_NORM:
                raise scenario_error(f"{name}.vector", f"a direction needs |vector| ≥ {MIN_DIRECTION_NORM:g}")
        elif self.vector:
            raise scenario_error(f"{name}.vector", f"only with direction: vector (got direction: {self.direction})")
        scenario_number(f"{name}.peak_N", self.peak_N, non_negative=True)
        for t in ("start_s", "rise_s", "hold_s", "fall_s"):
            scenario_number(f"{name}.{t}", getattr(self, t), non_negative=True)
        scenario_numbers(f"{name}.point_m", self.point_m, length=3)


def push_direction_W(push) -> np.ndarray:
    """Unit direction of a `PushConfig` in the world frame."""
    v = np.asarray(push.vector if push.direction == "vector" else DIRECTIONS_W[push.direction], float)
    return v / np.linalg.norm(v)


def push_magnitude_N(push, t: float) -> float:
    """Magnitude (N) of a push at time t (s): the trapezoid of the module docstring."""
    s = t - push.start_s
    if s <= 0.0:
        return 0.0
    if s < push.rise_s:
        return push.peak_N * s / push.rise_s
    s -= push.rise_s
    if s <= push.hold_s:
        return push.peak_N
    s -= push.hold_s
    if s < push.fall_s:
        return push.peak_N * (1.0 - s / push.fall_s)
    return 0.0
