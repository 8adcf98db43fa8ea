"""The paper's section 5: its experiments and its numbers, ours beside them, and the summary; `PAPER`,
the evaluation that runs one experiment as a study point (`kernel_drake.studies.scenario_set`)."""

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from kernel_drake import outputs as report
from kernel_drake.data import DIAGRAMS_DIR
from kernel_drake.imports import lazy
from kernel_drake.sim.scenario import CALIBRATED_Q7_RATE_RAD_PER_S
from kernel_drake.studies.evaluations import SIMULATE, Evaluation

builder = lazy("kernel_drake.sim.builder")

EXPERIMENTS = (
    "paper_single_kernel",
    "paper_three_kernels",
    "paper_frontal_push",
    "paper_push_below",
    "paper_push_left",
)
RATIO_TOLERANCE = 0.25  # beyond ±25 % the summary says why we think ours differs


def scenario_path(name: str) -> Path:
    """The shipped scenario file `diagrams/<name>.yaml`."""
    return DIAGRAMS_DIR / f"{name}.yaml"


def experiment_point(scenario, *, logs: bool = True):
    """The "paper" evaluation of one experiment: (the run's `Run.summary()`, {"run": the `Run`}); the run
    comes back whatever `logs` says: its figures and recording are drawn from it."""
    run = builder.run_built(scenario, *builder.build_diagram(scenario))
    return run.summary(), {"run": run}


PAPER = Evaluation("paper", experiment_point, SIMULATE.headline_metrics)


def _get(*keys):
    def pick(summary):
        value = summary
        for key in keys:
            value = value[key]
        return float(value)

    return pick


@dataclass(frozen=True)
class PaperNumber:
    """One number of the paper's section 5 and how we compute ours from a run's summary."""

    experiment: str
    quantity: str
    paper: float
    unit: str
    ours: Callable[[dict], float]
    kind: str  # "calibrated" or "predicted"
    paper_text: str = ""  # the paper's wording when it gives a range or an approximation
    why: str = ""  # why we think ours differs, shown when the ratio is off by more than 25 %


PUSH_NOT_GIVEN = "The paper gives neither the push's magnitude nor its timing (ours: 10 N, 0.5-2.6 s), and the deviation scales with it."
IDEAL_SERVO = (
    "Our sensor is ideal and the servo's model is the plant, so the sensor-frame feedforward cancels the "
    "push on joints 1-6 exactly; only joint 7, beyond the sensor, deflects (by its torque over its "
    "stiffness 2·Ī7·ω²). The paper's hardware adds sensor error, joint flexibility and friction we do not model."
)
START_NOT_GIVEN = (
    "The paper gives no start configuration, and the drift depends on it: over 200 postures of the kind "
    "ours was chosen from, each calibrated like ours (`kernel-drake start-sensitivity`), the single "
    "trajectory's position error spans 1.1-10.8 mm in X, 1.0-11.3 mm in Y and 1.4-17.1 mm in Z, and the "
    "three trajectories' orientation error 0.042-0.131 rad (5th-95th percentiles); the paper's values lie "
    "inside, ours (arm.PAPER_START_Q_RAD, chosen by `kernel-drake choose-start` before comparing) too."
)


def _per_axis(experiment, quantity, block, values, *, why, texts=None) -> list[PaperNumber]:
    """One predicted number per world axis: `quantity` with {axis}, ours the max abs of the summary's
    `block` ("max_abs_xyz"), the paper's from `values` (and its wording from `texts`), by axis name."""
    numbers = []
    for axis, value in values.items():
        i = "XYZ".index(axis)
        numbers.append(PaperNumber(
            experiment, quantity.format(axis=axis), value, "mm",
            lambda s, i=i: s[block[0]][block[1]]["max_abs_xyz"][i], "predicted",
            paper_text=(texts or {}).get(axis, ""), why=why,
        ))  # fmt: skip
    return numbers


# fmt: off
PAPER_NUMBERS = (
    PaperNumber(
        "paper_single_kernel",
        "theoretical orientation error at 3 s (Fig. 5, 1 kernel traj.)",
        0.1846,
        "rad",
        _get("theoretical", "orientation_error_rad", "final"),
        "calibrated",
        why="It is the calibration point: the q7 rate is chosen to match it.",
    ),
    *_per_axis(
        "paper_single_kernel", "theoretical position error {axis}, max abs (Fig. 6)", ("theoretical", "position_error_mm"),
        {"X": 7.263, "Y": 4.43, "Z": 4.21}, why=START_NOT_GIVEN,
    ),
    PaperNumber(
        "paper_three_kernels",
        "theoretical orientation error at 3 s (Fig. 5, 3 kernel traj.)",
        0.0454,
        "rad",
        _get("theoretical", "orientation_error_rad", "final"),
        "predicted",
        why=START_NOT_GIVEN,
    ),
    PaperNumber(
        "paper_frontal_push",
        "orientation deviation, measured vs theoretical, max (Fig. 8)",
        0.0171,
        "rad",
        _get("deviation", "orientation_rad", "max"),
        "predicted",
        why=IDEAL_SERVO + " A frontal push acts along the tool axis here and has almost no moment about joint 7.",
    ),
    *_per_axis(
        "paper_frontal_push", "position deviation {axis}, measured vs theoretical, max abs (Fig. 9)",
        ("deviation", "position_mm"), {"X": 1.5, "Y": 4.0, "Z": 1.5}, texts={"X": "1-2", "Y": "about 4", "Z": "1-2"},
        why=IDEAL_SERVO,
    ),
    PaperNumber(
        "paper_push_below",
        "measured orientation error, max (Fig. 11, not re-anchored)",
        0.087,
        "rad",
        _get("measured", "orientation_error_rad", "max"),
        "predicted",
        why=(
            "Never re-anchored, our measured error is the single kernel trajectory's theoretical drift "
            "(0.1846 rad, the calibration point) plus the push's few mrad. The paper's own theoretical "
            "error for one kernel trajectory is 0.1846 rad, so its below-push run must have moved less "
            "along the kernel than its Fig. 5 run; the text does not say how much."
        ),
    ),
    *_per_axis(
        "paper_push_below", "measured position error {axis}, max abs (not re-anchored)", ("measured", "position_error_mm"),
        {"Z": 20.0, "Y": 11.0}, texts={"Z": "up to 20", "Y": "11"}, why=START_NOT_GIVEN,
    ),
    PaperNumber(
        "paper_push_left",
        "orientation deviation, measured vs theoretical, max (Fig. 14)",
        0.0045,
        "rad",
        _get("deviation", "orientation_rad", "max"),
        "predicted",
        why=IDEAL_SERVO + " " + PUSH_NOT_GIVEN,
    ),
)
# fmt: on

READINGS = """How we read the paper's numbers: "deviation" (frontal push: "the deviation is 0.0171 rad"; "about 4 mm
difference from the theoretically estimated error"; push from the left: "very small, 0.0045 rad ... close to the
theoretically estimated values", which only fits the 0.0454 rad theoretical error as a difference) is the angle
between the measured and the theoretical tool orientation and the difference of their positions; "error" (push
from below: "the end-effector orientation could not be maintained ... the error is 0.087 rad"; "errors on the
end-effector position reaching 20 mm in Z and 11 mm in Y") is the measured pose against the start pose."""


def compare(summaries: dict) -> list[dict]:
    """One row per paper number: the paper's value, ours, their ratio, calibrated/predicted, and why if off."""
    rows = []
    for number in PAPER_NUMBERS:
        ours = number.ours(summaries[number.experiment])
        ratio = ours / number.paper
        off = abs(ratio - 1.0) > RATIO_TOLERANCE
        rows.append(
            {
                "experiment": number.experiment,
                "quantity": number.quantity,
                "unit": number.unit,
                "paper": number.paper,
                "paper_text": number.paper_text or f"{number.paper:g}",
                "ours": ours,
                "ratio": ratio,
                "kind": number.kind,
                "within_25_percent": not off,
                "why": number.why if off else "",
            }
        )
    return rows


def format_value(value: float | None, unit: str) -> str:
    """A compared value as the tables print it: 4 decimals in rad, 2 otherwise; "–" for none."""
    return "–" if value is None else (f"{value:.4f}" if unit == "rad" else f"{value:.2f}")


def markdown_table(rows: list[dict]) -> str:
    """The comparison rows as the summary's table: paper, ours, ratio, calibrated or predicted (and,
    when the rows carry it, the realistic-hardware band: `kernel_drake.experiments.hardware_prediction`)."""
    realistic = any("realistic_median" in r for r in rows)
    return report.markdown_table(
        ("experiment", "quantity", "unit", "paper", "ours", "ours / paper", "calibrated or predicted")
        + ((REALISTIC_COLUMN,) if realistic else ()),
        [
            (
                r["experiment"],
                r["quantity"],
                r["unit"],
                r["paper_text"],
                format_value(r["ours"], r["unit"]),
                f"{r['ratio']:.2f}",
                r["kind"],
            )
            + ((realistic_band(r),) if realistic else ())
            for r in rows
        ],
    )


REALISTIC_COLUMN = "realistic hardware: median [5–95 %]"


def realistic_band(row: dict) -> str:
    """ "median [p05–p95], paper inside|outside" of a row with a realistic-hardware prediction."""
    if "realistic_median" not in row:
        return "–"
    u = row["unit"]
    inside = "inside" if row["paper_inside_band"] else "outside"
    return f"{format_value(row['realistic_median'], u)} [{format_value(row['realistic_p05'], u)}–{format_value(row['realistic_p95'], u)}], paper {inside}"


def _experiments_table(summaries: dict) -> str:
    def xyz(values):
        return ", ".join(f"{x:.2f}" for x in values)

    return report.markdown_table(
        (
            "experiment",
            "anchors",
            "theoretical orientation [rad]",
            "measured orientation [rad]",
            "deviation [rad]",
            "theoretical position XYZ",
            "measured position XYZ",
            "deviation XYZ",
            "peak push [N]",
        ),
        [
            (
                name,
                s["kernel"]["anchors"],
                f"{s['theoretical']['orientation_error_rad']['max']:.4g}",
                f"{s['measured']['orientation_error_rad']['max']:.4g}",
                f"{s['deviation']['orientation_rad']['max']:.4g}",
                xyz(s["theoretical"]["position_error_mm"]["max_abs_xyz"]),
                xyz(s["measured"]["position_error_mm"]["max_abs_xyz"]),
                xyz(s["deviation"]["position_mm"]["max_abs_xyz"]),
                f"{s['push']['peak_N']:.1f}",
            )
            for name, s in summaries.items()
        ],
    )


def markdown_summary(rows: list[dict], summaries: dict, *, extra: str = "") -> str:
    """The reproduction's summary in Markdown: the start and calibration, the numbers beside the paper's, why ours
    differs where it does by more than 25 %, and every experiment."""
    whys = [r for r in rows if r["why"]]
    parts = [
        "# The paper's section 5, reproduced",
        "",
        f"Start configuration: `kernel_drake.robot.arm.PAPER_START_Q_RAD`; q7 rate {CALIBRATED_Q7_RATE_RAD_PER_S} rad/s, "
        "calibrated so that the single kernel trajectory's theoretical orientation error at 3 s is the paper's "
        "0.1846 rad. Every other number is a prediction.",
        "",
        markdown_table(rows),
        "",
        READINGS,
        "",
        "## Where ours differs by more than 25 %",
        "",
        *[f"* **{r['experiment']}, {r['quantity']}** (ours / paper = {r['ratio']:.2f}): {r['why']}" for r in whys],
        "",
        "## Every experiment (max over the run; mm for positions)",
        "",
        _experiments_table(summaries),
    ]
    if extra:
        parts += ["", extra]
    return "\n".join(parts) + "\n"


def ordering_checks(summaries: dict) -> dict:
    """The orderings the paper found, in our numbers."""
    s = summaries
    return {
        "three kernel trajectories give a smaller theoretical orientation error than one": s["paper_three_kernels"][
            "theoretical"
        ]["orientation_error_rad"]["final"]
        < s["paper_single_kernel"]["theoretical"]["orientation_error_rad"]["final"],
        "the push from below without re-anchoring deviates more than the frontal push with re-anchoring": s[
            "paper_push_below"
        ]["measured"]["orientation_error_rad"]["max"]
        > s["paper_frontal_push"]["measured"]["orientation_error_rad"]["max"]
        and s["paper_push_below"]["deviation"]["orientation_rad"]["max"]
        > s["paper_frontal_push"]["deviation"]["orientation_rad"]["max"],
    }
