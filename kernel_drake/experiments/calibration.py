"""The one number the paper does not give: the q7 rate of the kernel law, calibrated so that the
single kernel trajectory's theoretical orientation error at 3 s (the paper's Fig. 5, one kernel
trajectory) equals the paper's (`CALIBRATION_TARGET_RAD`, the calibrated one of
`kernel_drake.experiments.paper.PAPER_NUMBERS`). Every other figure of the reproduction is a prediction.

* `calibrate_q7_rate`: through the diagram (`kernel-drake calibrate`; the result is
  `kernel_drake.sim.scenario.CALIBRATED_Q7_RATE_RAD_PER_S`);
* `planned_errors` and `kinematic_rate`: the same kinematically, for any start posture (the
  theoretical trajectories of planned anchors; `kernel_drake.experiments.starts.start_sensitivity`).
"""

from __future__ import annotations

import copy

import numpy as np
from scipy.optimize import brentq

from kernel_drake.experiments.paper import PAPER_NUMBERS, scenario_path
from kernel_drake.kinematics.pose import pose_error
from kernel_drake.kinematics.sensibility import jacobian, kernel_direction_from_jacobian
from kernel_drake.sim.builder import build_diagram
from kernel_drake.sim.scenario import load_scenario

CALIBRATION = next(number for number in PAPER_NUMBERS if number.kind == "calibrated")
CALIBRATION_TARGET_RAD = CALIBRATION.paper  # 0.1846 rad
RATE_BRACKET_RAD_PER_S = (0.05, 0.5)  # the diagram's root search
KINEMATIC_RATE_BRACKET_RAD_PER_S = (0.02, 1.0)  # the kinematic one (any start posture)


def theoretical_error_rad(scenario, rate: float) -> float:
    """Theoretical orientation error at the end of a never re-anchored kernel trajectory.

    Without re-anchoring events the source's q_d(t) is a closed form, so evaluating the diagram's
    theoretical monitor at t = duration gives what the simulation logs there.
    """
    scenario = copy.deepcopy(scenario)
    scenario.kernel.rate_rad_per_s = [rate]
    diagram, handles = build_diagram(scenario)
    context = diagram.CreateDefaultContext()
    context.SetTime(scenario.duration_s)
    monitor = handles.monitors["theoretical"]
    return float(monitor.GetOutputPort("orientation_error").Eval(monitor.GetMyContextFromRoot(context))[0])


def calibrate_q7_rate(*, target_rad: float = CALIBRATION_TARGET_RAD) -> float:
    """The q7 rate (rad/s) at which the paper's single-kernel scenario ends `target_rad` off."""
    scenario = load_scenario(scenario_path(CALIBRATION.experiment))
    if scenario.kernel.period_s != 0:
        raise ValueError("calibrate on the never re-anchored trajectory (kernel.period_s = 0)")
    return brentq(lambda w: theoretical_error_rad(scenario, w) - target_rad, *RATE_BRACKET_RAD_PER_S, xtol=1e-7)


def planned_errors(arm, q0, rate, *, segments, duration_s=3.0, samples_per_segment=30):
    """(max orientation error rad, max |position error| per axis mm) of `segments` planned kernel
    segments from q0 with q7 at `rate` (rad/s) over `duration_s`, against the pose at q0."""
    X0 = arm.tool_pose(q0)
    q = np.array(q0, float)
    worst_angle, worst_p = 0.0, np.zeros(3)
    step = duration_s / segments
    for _ in range(segments):
        D = kernel_direction_from_jacobian(jacobian(arm, q), [6]).ravel()
        for s in np.linspace(0.0, step, samples_per_segment + 1)[1:]:
            error = pose_error(X0, arm.tool_pose(q + s * rate * D))
            worst_angle, worst_p = (
                max(worst_angle, error.angle_rad),
                np.maximum(worst_p, np.abs(error.position_m) * 1e3),
            )
        q = q + step * rate * D
    return worst_angle, worst_p


def kinematic_rate(arm, q0, *, target_rad: float = CALIBRATION_TARGET_RAD) -> float:
    """The q7 rate at which one planned kernel trajectory from q0 drifts `target_rad` in 3 s.
    Raises ValueError when no rate in KINEMATIC_RATE_BRACKET_RAD_PER_S does."""
    return brentq(lambda w: planned_errors(arm, q0, w, segments=1)[0] - target_rad, *KINEMATIC_RATE_BRACKET_RAD_PER_S)
