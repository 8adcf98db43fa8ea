"""What a study point computes: an `Evaluation` — its name (a study file's `evaluate`), a function
of the point's scenario, the summary paths a results table shows when the study names none, and
the paths its summary has (`summary_paths`, patterns: `*` one name, or everything below at the
end; `[]` a list, indexed or whole), so a study file's metrics are checked before anything runs
(`path_problem`).

The studies know `SIMULATE` (the run's `Run.summary()`); a caller that has other evaluations
passes them in (`with_evaluations(...)`, e.g. the start-posture predictions of
`kernel_drake.experiments.study_evaluations.PLANNED_ERRORS`), so the studies never import what they run.
"""

from __future__ import annotations

import difflib
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass

from kernel_drake.imports import lazy
from kernel_drake.sim.scenario import Scenario

builder = lazy("kernel_drake.sim.builder")  # a study's spec names its evaluations before any is run


@dataclass(frozen=True)
class Evaluation:
    """`function(scenario, *, logs) -> (summary dict, named arrays or None)`: a module-level
    function (a Dask worker imports it by name); `headline_metrics`: the default table columns;
    `has_logs`: whether it can keep a point's logged arrays (`logs: true`); `summary_paths`: the
    patterns of every path its summary has (None: not declared, a metric is then not checked)."""

    name: str
    function: Callable[..., tuple[dict, dict | None]]
    headline_metrics: tuple[str, ...]
    has_logs: bool = False
    summary_paths: tuple[str, ...] | None = None


def _pattern_steps(pattern: str) -> list[str]:
    """`a.b[]` → ["a", "b", "[]"]."""
    return [step for part in pattern.split(".") for step in re.findall(r"[^\[\]]+|\[\]", part)]


def _matches(steps: list, pattern: str) -> bool:
    """Whether `steps` (parse_path's: names and indices) are a path of `pattern`."""
    wanted = _pattern_steps(pattern)
    for i, want in enumerate(wanted):
        if want == "*" and i == len(wanted) - 1:
            return len(steps) > i
        if i >= len(steps):
            return want == "[]" and i == len(wanted) - 1  # the list, whole
        step = steps[i]
        if want == "[]":
            if not isinstance(step, int):
                return False
        elif isinstance(step, int) or (want != "*" and want != step):
            return False
    return len(steps) == len(wanted)


def path_problem(evaluation: Evaluation, steps: list, path: str) -> str | None:
    """Why `path` (its `steps`) is no path of `evaluation`'s summary, with the closest ones; None if it is
    one or the evaluation declares no paths."""
    if evaluation.summary_paths is None or any(_matches(steps, p) for p in evaluation.summary_paths):
        return None
    names = [p.replace("[]", "[0]") for p in evaluation.summary_paths]
    close = difflib.get_close_matches(path, names, n=3, cutoff=0.6)
    hint = f" (did you mean {' or '.join(repr(c) for c in close)}?)" if close else ""
    return f"{path[:80]!r} is not in the summary of evaluate: {evaluation.name}{hint}"


def simulate_summary(scenario: Scenario, *, logs: bool):
    """The "simulate" evaluation: the run's summary (`Run.summary()` without its wall time, which
    `run_point` measures) and, with `logs`, its logged arrays."""
    run = builder.run_built(scenario, *builder.build_diagram(scenario))
    return run_summary(run), (run.arrays() if logs else None)


def run_summary(run) -> dict:
    """A `Run`'s summary as a point file keeps it: without its wall time, which `run_point` measures."""
    summary = run.summary()
    summary["stats"] = {k: v for k, v in summary["stats"].items() if k != "simulation_wall_time_s"}
    return summary


_POSE = ("orientation_error_rad.max", "orientation_error_rad.final", "position_error_mm.max_abs_xyz[]",
         "position_error_mm.final_xyz[]", "position_error_mm.max_norm")  # fmt: skip
# Every path of `Run.summary()` (tests/studies/test_summary_paths.py holds a run's summary to it).
RUN_SUMMARY_PATHS = (
    "scenario",
    "duration_s",
    *(f"{kind}.{leaf}" for kind in ("measured", "theoretical") for leaf in _POSE),
    "deviation.orientation_rad.max",
    "deviation.orientation_rad.final",
    "deviation.position_mm.max_abs_xyz[]",
    "deviation.position_mm.final_xyz[]",
    "tracking_error_rad.rms",
    "tracking_error_rad.max_abs[]",
    "kernel.anchors",
    "kernel.anchor_times_s[]",
    "kernel.desired_joint_travel_rad.*",
    "kernel.status",
    "kernel.held_from_s",
    "kernel.min_singular_value",
    "kernel.kernel_dimensions[]",
    "torque_Nm.peak_abs[]",
    "torque_Nm.saturated",
    "push.peak_N",
    "sensor.peak_force_N",
    "stats.*",
)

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
    summary_paths=RUN_SUMMARY_PATHS,
)
EVALUATIONS: Mapping[str, Evaluation] = {SIMULATE.name: SIMULATE}


def with_evaluations(*extra: Evaluation) -> dict[str, Evaluation]:
    """`EVALUATIONS` and `extra`, by name."""
    return {**EVALUATIONS, **{evaluation.name: evaluation for evaluation in extra}}
