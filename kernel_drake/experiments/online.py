"""Do online anchors make the redundant joints oscillate? (Drake issue 9773 saw it with closed-loop
differential IK.) Measured and projected anchors every N servo samples under a long push from the
left (`kernel-drake online`, `tests/test_online.py`).

The criterion, one definition for the script and the test: the oscillation of the tracking error
(`Run.oscillation_rad`) late in the run (`LATE`, fractions of the duration) must not exceed
`GROWTH_FACTOR` times the early one (`EARLY`) plus `GROWTH_FLOOR_RAD` (`oscillation_grows`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from kernel_drake.outputs import OutputDirectory, write_json, wrote_line
from kernel_drake.sim.builder import simulate
from kernel_drake.sim.scenario import ServoConfig, loads_scenario
from kernel_drake.studies.evaluations import Evaluation
from kernel_drake.studies.scenario_set import run_scenarios
from kernel_drake.viz import method_plots

ANCHORS = ("measured", "projected")
SAMPLES = (1, 3, 10, 100, 1000)  # anchor every N servo samples
SERVO_PERIOD_S = ServoConfig().period_s  # the default servo's, which the scenario keeps
# −0.1 rad/s keeps a 10 s self-motion inside the joint limits (the regime stays the same).
SOURCE = "online_stability"  # the scenarios' name in errors (they are made here, not read from a file)
SCENARIO = """duration_s: {duration}
log_period_s: 0.01
kernel: {{rate_rad_per_s: [-0.1], period_s: {period}, anchor: {anchor}}}
pushes: [{{direction: left, peak_N: 10.0, start_s: 0.5, rise_s: 0.3, hold_s: 9.0, fall_s: 0.0}}]
"""
EARLY_START_S = 2.0  # after the push has risen
EARLY_END, LATE = 0.5, (0.65, 0.95)  # fractions of the duration
MIN_DURATION_S = EARLY_START_S / EARLY_END  # shorter, the early window is empty
GROWTH_FACTOR = 1.25
GROWTH_FLOOR_RAD = 2e-5


def scenario_text(anchor: str, samples: int, duration_s: float = 10.0) -> str:
    """The scenario's text: `anchor` anchors every `samples` servo samples, for `duration_s` seconds."""
    return SCENARIO.format(duration=duration_s, period=samples * SERVO_PERIOD_S, anchor=anchor)


def scenario(anchor: str, samples: int, duration_s: float = 10.0, overrides=()):
    """The scenario: `anchor` anchors every `samples` servo samples, for `duration_s` seconds, with
    `overrides` (PATH=VALUE, the command's --set) applied."""
    return loads_scenario(scenario_text(anchor, samples, duration_s), source=SOURCE, overrides=overrides)


def online_point(scenario, *, logs: bool = False) -> tuple[dict, dict]:
    """The "online" evaluation (a study point: `kernel_drake.studies.scenario_set`): ({"stats":
    {"stopped_early": …}}, {"run": the Run}); the oscillations are measured from the run here."""
    run = simulate(scenario)
    return {"stats": {"stopped_early": run.stats.get("stopped_early")}}, {"run": run}


ONLINE = Evaluation("online", online_point, ())


def oscillations(run, duration_s: float) -> tuple[float, float]:
    """(early, late) oscillation of the run's tracking error (rad); the run must be longer than
    MIN_DURATION_S."""
    if not duration_s > MIN_DURATION_S:
        raise ValueError(f"the early window needs a run longer than {MIN_DURATION_S:g} s, got {duration_s:g} s")
    return (
        run.oscillation_rad(EARLY_START_S, EARLY_END * duration_s),
        run.oscillation_rad(LATE[0] * duration_s, LATE[1] * duration_s),
    )


def oscillation_grows(early_rad: float, late_rad: float) -> bool:
    """The criterion: the late oscillation exceeds GROWTH_FACTOR × the early one + GROWTH_FLOOR_RAD."""
    return late_rad > GROWTH_FACTOR * early_rad + GROWTH_FLOOR_RAD


def run_table(duration_s: float = 10.0, log=print, *, overrides=(), workers=None, scheduler=None):
    """(rows, runs by anchor: [(samples, run)]) for every anchor source and every N of SAMPLES with
    `overrides` (the --set), the runs as study points (`run_scenarios`: a LocalCluster of `workers`,
    or the scheduler at `scheduler`)."""
    cases = [(anchor, samples) for anchor in ANCHORS for samples in SAMPLES]
    loaded = [(SOURCE, scenario(anchor, samples, duration_s, overrides)) for anchor, samples in cases]
    texts = [scenario_text(anchor, samples, duration_s) for anchor, samples in cases]
    points = run_scenarios(loaded, ONLINE, overrides=overrides, texts=texts, workers=workers, scheduler=scheduler,
                           label="online", log=log)  # fmt: skip
    rows, runs = [], {anchor: [] for anchor in ANCHORS}
    for (anchor, samples), point in zip(cases, points):
        run = point["arrays"]["run"]
        runs[anchor].append((samples, run))
        early, late = oscillations(run, duration_s)
        rows.append({"anchor": anchor, "every_samples": samples, "oscillation_early_rad": early,
                     "oscillation_late_rad": late,
                     "max_abs_tracking_error_rad": float(np.abs(run.tracking_error_rad).max())})  # fmt: skip
        log(f"{anchor:9s} every {samples:4d} samples: oscillation {early:.2e} -> {late:.2e} rad, "
            f"max |q - q_d| {rows[-1]['max_abs_tracking_error_rad']:.2e} rad")  # fmt: skip
    return rows, runs


def stability(*, out_dir, duration_s: float = 10.0, overrides=(), log=print, workers=None, scheduler=None) -> dict:
    """Run the table with `overrides` (the --set; on the study engine); write online_stability.png and
    online_stability.json into out_dir."""
    out = Path(out_dir)
    rows, runs = run_table(duration_s, log, overrides=overrides, workers=workers, scheduler=scheduler)
    result = {
        "rows": rows,
        "grows": [r for r in rows if oscillation_grows(r["oscillation_early_rad"], r["oscillation_late_rad"])],
    }
    with OutputDirectory(out) as staging:
        method_plots.online_stability(staging / "online_stability.png", runs)
        write_json(staging / "online_stability.json", result)
    grows = len(result["grows"])
    log(
        f"{grows} of {len(rows)} runs' oscillation grows" if grows else f"no run's oscillation grows ({len(rows)} runs)"
    )
    log(wrote_line(out, ["online_stability.json", "online_stability.png"]))
    return result
