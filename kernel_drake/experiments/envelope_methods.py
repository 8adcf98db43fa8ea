"""The force envelope's methods (each a way of generating the desired motion, as overrides of the
arm's scenario file) and the settings of its trials: what `kernel-drake force-envelope` offers
before anything is simulated (`kernel_drake.experiments.envelope` runs them)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

__all__ = ["METHODS", "Method", "Settings"]


class Method(NamedTuple):
    """A way of generating the desired motion, as overrides of the arm's scenario file."""

    description: str
    overrides: tuple[str, ...]
    rate_rad_per_s: float | None = None  # every independent joint's rate (cap) set to this; None: the file's
    # the posture moves with the push (its limit depends on how fast the push grows): the moving
    # search of the module docstring
    moves: bool = False
    # what a moving method can reach: the static climb ("climb") or the best posture ("best")
    reaches: str = "climb"


METHODS = {
    "hold_still": Method(
        "holding still: no self-motion (kernel rates 0)", ("kernel.period_s=0.0",), rate_rad_per_s=0.0
    ),
    "paper_planned_1s": Method(
        "the paper's planned kernel trajectories, re-anchored every 1 s",
        ("kernel.period_s=1.0", "kernel.anchor=planned"),
    ),
    "online_projected": Method(
        "online projected anchors every 3 servo samples, midpoint segments",
        ("kernel.period_s=0.003", "kernel.anchor=projected", "kernel.integration=midpoint"),
    ),
    "force_aware": Method(
        "the force-aware kernel law: self-motion up the torque margin's gradient under the measured wrench "
        "(rates capped at 0.5 rad/s, re-anchored every 50 ms, as diagrams/force_aware_push.yaml)",
        ("kernel.law=force_aware", "kernel.period_s=0.05", "kernel.anchor=planned", "kernel.manifold_iterations=1"),
        rate_rad_per_s=0.5,
        moves=True,
    ),
    "planned": Method(
        "the planned kernel law: self-motion to the best posture reachable before the sensed push, growing at its "
        "sensed rate, outgrows a posture on the way (rates capped at 1.5 rad/s, their changes at 4 rad/s², every "
        "joint within 0.6 × its velocity limit, re-anchored every 20 ms)",
        (
            "kernel.law=planned",
            "kernel.period_s=0.02",
            "kernel.anchor=planned",
            "kernel.manifold_iterations=1",
            "kernel.planned.rule=timed",
            "kernel.planned.max_rate_change_rad_per_s2=4.0",
            "kernel.planned.velocity_fraction=0.6",
        ),
        rate_rad_per_s=1.5,
        moves=True,
        reaches="best",
    ),
    "pseudoinverse": Method(
        "the pseudo-inverse baseline: J⁺ feedback on the measured pose + null-space self-motion",
        (
            "kernel.method=pseudoinverse",
            "kernel.period_s=0.0",
            "kernel.task_gain_per_s=20.0",
            "kernel.feedback=measured",
        ),
    ),
}


@dataclass(frozen=True)
class Settings:
    """The trials' push timing (s) and the search's length: a search's push rises at its static limit
    at q0 over `ramp_s`, or over `moving_ramp_s` for the methods whose posture moves with the push
    (`Method.moves`; None: `ramp_s`)."""

    start_s: float = 0.1
    ramp_s: float = 0.6
    hold_s: float = 0.1
    steps: int = 14  # at most this many trials per search
    moving_ramp_s: float | None = 3.0
    resolution: float = 0.002  # a search stops on a bracket ≤ this × its held peak …
    floor_N: float = 0.05  # … or ≤ this many N (a limit near 0)

    def ramp_for(self, method: str) -> float:
        """The time (s) `method`'s push takes to reach the static limit at q0."""
        moving = METHODS[method].moves and self.moving_ramp_s is not None
        return self.moving_ramp_s if moving else self.ramp_s
