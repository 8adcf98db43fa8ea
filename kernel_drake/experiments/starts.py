"""The start configurations, which the paper does not give: how ours were chosen, and how much the
paper's predicted numbers depend on the choice.

* `choose_paper_start` (`kernel-drake choose-start`): among paper-style postures of the default arm
  that meet `kernel_drake.kinematics.postures.is_paper_style`, the one whose 6×7 Jacobian [L; A] has the
  largest smallest singular value (seeded random search), rounded to `ROUND_RAD`.
* `choose_arm8_start` (`kernel-drake choose-start-arm8`): the 8-joint arm's, by the criterion of
  `evaluate_arm8_start`.
* `start_sensitivity` (`kernel-drake start-sensitivity`): for seeded paper-style postures, each with
  its own kinematically calibrated q7 rate (`kernel_drake.experiments.calibration.kinematic_rate`), the single
  trajectory's position error and the three trajectories' orientation error, as percentiles
  beside the paper's numbers and ours. The postures are the points of a study
  (diagrams/studies/start_sensitivity.yaml, evaluated by `kernel_drake.experiments.study_evaluations.planned_summary`) run
  on Dask.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from kernel_drake.config import ConfigError
from kernel_drake.experiments.paper import PAPER_NUMBERS
from kernel_drake.experiments.study_evaluations import STUDY_EVALUATIONS, predicted
from kernel_drake.kinematics.postures import paper_style_postures
from kernel_drake.kinematics.sensibility import SingularConfigurationError, kernel_direction_from_jacobian, sensibility
from kernel_drake.outputs import markdown_table
from kernel_drake.robot.arm import MODELS_DIR, PAPER_START_Q_RAD, load_arm
from kernel_drake.sim.scenario import CALIBRATED_Q7_RATE_RAD_PER_S
from kernel_drake.studies.runner import run_study
from kernel_drake.studies.spec import STUDIES_DIR, load_study

ROUND_RAD = 0.05  # a chosen start is rounded to this (and re-checked)
ARM8_MODEL = MODELS_DIR / "arm8_8dof.urdf"
ARM8_INDEPENDENT = ("joint3", "joint8")
ARM8_LINE_S = 3.0  # the single-kernel scenario's straight kernel line, checked at 31 points


def round_posture(q, step: float = ROUND_RAD) -> np.ndarray:
    """The configuration `q` (rad) rounded to multiples of `step` (rad), without −0.0."""
    return np.round(np.asarray(q) / step) * step + 0.0  # (+ 0.0: no −0.0)


def choose_paper_start(*, samples: int = 3000, seed: int = 2):
    """(arm, q, its Sensibility): the paper arm's start, from `samples` seeded candidates."""
    arm = load_arm()
    best = None
    for q in paper_style_postures(arm, np.random.default_rng(seed), tries=samples):
        sigma = sensibility(arm, q).sigma_min
        if best is None or sigma > best[0]:
            best = (sigma, q)
    if best is None:
        raise ConfigError(f"--samples: none of {samples} candidate postures meets the criterion; draw more")
    q = round_posture(best[1])
    return arm, q, sensibility(arm, q)


def arm8_candidate(rng: np.random.Generator) -> np.ndarray:
    """A posture of the 8-joint arm of the kind its start was chosen from (q1 = 0, the elbow bent:
    q4 in 0.1-1.2 rad, the wrist pitched by either sign: |q6| in 0.4-1.2 rad), before the
    criterion of `evaluate_arm8_start`."""
    return np.array(
        [
            0.0,
            rng.uniform(0.1, 0.8),
            rng.uniform(-0.8, 0.8),
            rng.uniform(0.1, 1.2),
            rng.uniform(-1.0, 1.0),
            rng.choice([-1.0, 1.0]) * rng.uniform(0.4, 1.2),
            rng.uniform(-1.0, 1.0),
            rng.uniform(-0.8, 0.8),
        ]
    )


class Arm8Start(NamedTuple):
    """How a candidate start of the 8-joint arm scores (`evaluate_arm8_start`)."""

    score: float  # min(sigma_min, sigma_dependent)
    sigma_min: float  # of the 6×8 Jacobian [L; A]
    sigma_dependent: float  # of its 6×6 block of the dependent joints
    max_rate_rad_per_s: float  # the fastest joint at the rates ω
    D: np.ndarray  # 8×2 kernel directions, the independent joints at unit rate
    drift_rad: float  # the largest tool orientation error along the kernel line


def _kernel_line_drift(arm, q, qdot) -> float | None:
    """The largest tool orientation error (rad) along q + t·qdot, 0 ≤ t ≤ ARM8_LINE_S, or None if
    the line comes within 0.3 rad of a joint limit or below σ_min 0.1."""
    R0 = arm.tool_pose(q).rotation()
    drift = 0.0
    for t in np.linspace(0.0, ARM8_LINE_S, 31):
        qt = q + t * qdot
        if np.any(qt < arm.q_lower_rad + 0.3) or np.any(qt > arm.q_upper_rad - 0.3):
            return None
        if sensibility(arm, qt).sigma_min < 0.1:
            return None
        drift = max(drift, R0.inverse().multiply(arm.tool_pose(qt).rotation()).ToAngleAxis().angle())
    return drift


def evaluate_arm8_start(arm, q, independent, omega) -> Arm8Start | None:
    """The 8-joint arm's criterion (`kernel-drake choose-start-arm8` says it in full): the tool in
    front (x > 0.35 m) at a working height (0.1 m < z < 0.4 m), no entry of D above 2, and along
    the kernel line q + t·D·ω a σ_min ≥ 0.1, 0.3 rad from every joint limit and an orientation
    drift ≤ 0.1 rad. None if q fails it."""
    p = arm.tool_pose(q).translation()
    if not (p[0] > 0.35 and 0.1 < p[2] < 0.4):
        return None
    s = sensibility(arm, q)
    try:
        D = kernel_direction_from_jacobian(s.jacobian, independent)
    except SingularConfigurationError:
        return None
    if np.abs(D).max() > 2.0:
        return None
    dependent = [j for j in range(arm.n) if j not in independent]
    sigma_dep = float(np.linalg.svd(s.jacobian[:, dependent], compute_uv=False)[-1])
    qdot = D @ omega
    drift = _kernel_line_drift(arm, q, qdot)
    if drift is None or drift > 0.1:
        return None
    return Arm8Start(min(s.sigma_min, sigma_dep), s.sigma_min, sigma_dep, float(np.abs(qdot).max()), D, drift)


def choose_arm8_start(*, samples: int = 8000, seed: int = 0):
    """(arm, q, ω, Arm8Start): the 8-joint arm's start, from `samples` seeded candidates, each
    tried with joint 8 turning either way at the calibrated rate."""
    arm = load_arm(ARM8_MODEL)
    independent = [arm.joint_index(name) for name in ARM8_INDEPENDENT]
    rate = CALIBRATED_Q7_RATE_RAD_PER_S
    rng = np.random.default_rng(seed)
    best = None
    for _ in range(samples):
        q = arm8_candidate(rng)
        for sense in (1.0, -1.0):
            omega = np.array([rate, sense * rate])
            result = evaluate_arm8_start(arm, q, independent, omega)
            if result is not None and (best is None or result.score > best[0].score):
                best = (result, q, omega)
    if best is None:
        raise ConfigError(f"--samples: none of {samples} candidate postures meets the criterion; draw more")
    q, omega = round_posture(best[1]), best[2]
    result = evaluate_arm8_start(arm, q, independent, omega)
    if result is None:
        raise ConfigError(f"--samples: the best start, rounded to {q.tolist()}, fails the criterion; draw more")
    return arm, q, omega, result


SENSITIVITY_QUANTITIES = (
    "position error X, 1 traj. (mm)",
    "position error Y, 1 traj. (mm)",
    "position error Z, 1 traj. (mm)",
    "orientation error, 3 traj. (rad)",
)
# The paper's values of those: Fig. 6's three axes, Fig. 5's three trajectories.
PAPER_SENSITIVITY = tuple(
    [n.paper for n in PAPER_NUMBERS if n.experiment == "paper_single_kernel" and n.unit == "mm"]
    + [n.paper for n in PAPER_NUMBERS if n.experiment == "paper_three_kernels"]
)


def start_sensitivity(*, samples: int = 200, seed: int = 5, out_dir=None, workers=None, scheduler=None, client=None,
                      log=print) -> dict:  # fmt: skip
    """The predictions of the first `samples` seeded paper-style starts that can be calibrated,
    through the study diagrams/studies/start_sensitivity.yaml (`kernel_drake.studies.spec`; on Dask:
    `client`, or `scheduler`, or a LocalCluster of `workers`; its points kept in `out_dir`,
    default out/studies/start_sensitivity/): their 5th, 50th and 95th percentiles, ours (from
    PAPER_START_Q_RAD) and the paper's, per SENSITIVITY_QUANTITIES."""
    study = load_study(STUDIES_DIR / "start_sensitivity.yaml", STUDY_EVALUATIONS)
    postures = study.axes[0].postures
    postures.seed, postures.count = seed, samples
    metrics = study.metric_paths()
    while True:  # the postures that cannot be calibrated are rows too: draw more until enough are
        table = run_study(study, out_dir=out_dir, client=client, workers=workers, scheduler=scheduler, plots=False,
                          log=log, evaluations=STUDY_EVALUATIONS)  # fmt: skip
        ok = table[table["status"] == "ok"]
        if len(ok) >= samples:
            break
        postures.count += samples - len(ok)
    rows = ok[metrics].to_numpy(float)[:samples]
    lo, med, hi = np.percentile(rows, [5, 50, 95], axis=0)
    return {
        "samples": len(rows),
        "paper": PAPER_SENSITIVITY,
        "ours": predicted(load_arm(), np.array(PAPER_START_Q_RAD)),
        "p5": lo,
        "median": med,
        "p95": hi,
        "out_dir": table.attrs["out_dir"],
    }


def sensitivity_table(result: dict) -> str:
    """The Markdown table of `start_sensitivity`'s result."""
    header = ("quantity", "paper", "ours (our start)", "5th percentile", "median", "95th percentile")
    return markdown_table(
        header,
        [
            (name, *(f"{result[key][i]:.4g}" for key in ("paper", "ours", "p5", "median", "p95")))
            for i, name in enumerate(SENSITIVITY_QUANTITIES)
        ],
    )
