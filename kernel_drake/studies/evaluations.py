"""What a study point computes: an `Evaluation` — its name (a study file's `evaluate`), a function
of the point's scenario, and the summary paths a results table shows when the study names none.

The studies know `SIMULATE` (the run's `Run.summary()`); a caller that has other evaluations
passes them in (`with_evaluations(...)`, e.g. the start-posture predictions of
`kernel_drake.experiments.starts.PLANNED_ERRORS`), so the studies never import what they run.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

from kernel_drake.imports import lazy
from kernel_drake.sim.scenario import Scenario

builder = lazy("kernel_drake.sim.builder")  # a study's spec names its evaluations before any is run


@dataclass(frozen=True)
class Evaluation:
    """`function(scenario, *, logs) -> (summary dict, named arrays or None)`: a module-level
    function (a Dask worker imports it by name); `headline_metrics`: the default table columns;
    `has_logs`: whether it can keep a point's logged arrays (`logs: true`)."""

    name: str
    function: Callable[..., tuple[dict, dict | None]]
    headline_metrics: tuple[str, ...]
    has_logs: bool = False


def simulate_summary(scenario: Scenario, *, logs: bool):
    """The "simulate" evaluation: the run's summary (`Run.summary()` without its wall time, which
    `run_point` measures) and, with `logs`, its logged arrays."""
    run = builder.run_built(scenario, *builder.build_diagram(scenario))
    summary = run.summary()
    summary["stats"] = {k: v for k, v in summary["stats"].items() if k != "simulation_wall_time_s"}
    return summary, (run.arrays() if logs else None)


SIMULATE = Evaluation(
    "simulate",
    simulate_summary,
    (
        "measured.orientation_error_rad.max",
        "theoretical.orientation_error_rad.max",
        "deviation.orientation_rad.max",
        "measured.position_error_mm.max_norm",
        "kernel.anchors",
        "torque_Nm.saturated",
    ),
    has_logs=True,
)
EVALUATIONS: Mapping[str, Evaluation] = {SIMULATE.name: SIMULATE}


def with_evaluations(*extra: Evaluation) -> dict[str, Evaluation]:
    """`EVALUATIONS` and `extra`, by name."""
    return {**EVALUATIONS, **{evaluation.name: evaluation for evaluation in extra}}
