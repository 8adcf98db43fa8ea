"""The evaluations a study file may name (`evaluate:`): "simulate" (a run's summary,
`kernel_drake.studies.evaluations.SIMULATE`), "planned_errors" (`PLANNED_ERRORS`: a start's
kinematically predicted errors at its own calibrated q7 rate, for the start-posture sensitivity of
`kernel_drake.experiments.starts`) and "contact" (a contact task's row of figures,
`kernel_drake.experiments.contact.CONTACT`: a study axis over any `contact:` or `task:` field).

A light module: a study file is loaded and checked with it, its metrics against the paths each
summary has, before the calibration, the arm model or the cluster is imported; a point's worker
imports them when it evaluates."""

from __future__ import annotations

import numpy as np

from kernel_drake.config import ConfigError, attached
from kernel_drake.experiments.contact import CONTACT
from kernel_drake.imports import lazy
from kernel_drake.studies.evaluations import Evaluation, with_evaluations

arm_ = lazy("kernel_drake.robot.arm")
calibration = lazy("kernel_drake.experiments.calibration")
sensibility = lazy("kernel_drake.kinematics.sensibility")

PREDICTED_PATHS = ("predicted.position_error_mm[]", "predicted.orientation_error_3_trajectories_rad")


def predicted(arm, q0) -> np.ndarray | None:
    """[position error X, Y, Z of one trajectory (mm), orientation error of three (rad)] from q0
    at its own calibrated rate; None if it cannot be calibrated or meets a singularity."""
    try:
        rate = calibration.kinematic_rate(arm, q0)
        _, p1 = calibration.planned_errors(arm, q0, rate, segments=1)
        a3, _ = calibration.planned_errors(arm, q0, rate, segments=3)
    except (sensibility.SingularConfigurationError, ValueError):
        return None
    return np.array([*p1, a3])


def planned_summary(scenario, *, logs: bool = False):
    """The "planned_errors" evaluation of a study point: `predicted` from the scenario's arm and start,
    as ({"predicted": {"position_error_mm": [x, y, z] of one trajectory,
    "orientation_error_3_trajectories_rad": ...}}, None). Raises ConfigError (the point is invalid)
    when the start cannot be calibrated or meets a singularity."""
    arm = arm_.load_arm(**scenario.arm.model_arguments())
    with attached(scenario.source):
        row = predicted(arm, scenario.arm.start(arm))
        if row is None:
            low, high = calibration.KINEMATIC_RATE_BRACKET_RAD_PER_S
            raise ConfigError(f"arm.q0_rad: no q7 rate in [{low:g}, {high:g}] rad/s calibrates this start "
                              "(or its kernel trajectory meets a singular configuration)")  # fmt: skip
    return {
        "predicted": {"position_error_mm": row[:3].tolist(), "orientation_error_3_trajectories_rad": float(row[3])}
    }, None


PLANNED_ERRORS = Evaluation(
    "planned_errors",
    planned_summary,
    (
        "predicted.position_error_mm[0]",
        "predicted.position_error_mm[1]",
        "predicted.position_error_mm[2]",
        "predicted.orientation_error_3_trajectories_rad",
    ),
    summary_paths=PREDICTED_PATHS,
)
STUDY_EVALUATIONS = with_evaluations(PLANNED_ERRORS, CONTACT)  # what a study file of ours may `evaluate`
