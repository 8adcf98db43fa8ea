"""The simulated force envelope: per push direction, the largest peak push the arm *holds*.

**Held** is the scenario's named stop criterion ``stop.criterion: held`` (`kernel_drake.systems.watchdog`:
deviation from the theoretical tool pose ≤ 5 mrad and ≤ 2 mm, no torque saturation longer than
10 ms, no hold or limit stop of the trajectory source). A trial is one run of the arm's scenario
file with `pushes[0]` a ramp along the direction — 0 until `start_s`, rising at the search's rate
to the trial's peak, held for `hold_s` — and the method's kernel settings (`METHODS`, overrides of
the file); it holds when it runs to its end, and when it stops, the criterion that stopped it, the
push at that instant (the *failure force*) and the push when the failing condition began (the
*onset force*: where the saturation's stretch began, else the failure force) are kept.

**One push history per search.** Every trial of a search pushes at the same rate, the static limit
at q0 over the method's ramp (`Settings.ramp_for`: `ramp_s`, 0.6 s, or `moving_ramp_s`, 3 s, for a
method whose posture moves with the push, `Method.moves`, which needs the time to self-move); a
trial's peak decides only where the rise stops. So all trials of a search are the same run until
the push reaches the smaller peak, and a trial that failed at force F bounds the limit by F: a
trial to any peak ≥ F repeats it up to its failure. That holds for a moving law too, whose limit
depends on how fast the push grows: the rate is the search's.

**The search** (`Bisection`), per arm × method × direction, until its bracket [largest held peak,
upper end] is at most `Settings.resolution` (0.2 %) of the held peak wide, or `Settings.floor_N`
(a limit near 0), or after `Settings.steps` trials — so the held force is measured to that
resolution whatever the first trial:

1. the first peak is `FIRST_FACTOR` × the static limit at q0 (`kernel_drake.kinematics.capacity`),
   for a moving method `CLIMB_FACTOR` × what it can reach (the force-aware law the static climb,
   `capacity.StaticEnvelope.climb_N`; the planned law the best posture, `best_N`); while no trial
   has failed the next peak doubles;
2. after a failure the upper end is the smallest failed peak or failure force, and the limit is
   estimated as the onset force less the push's rise over the servo's lag (`SERVO_LAG_S`: the
   servo's torque trails a rising push, so saturation begins that long after the push passed what
   the arm holds); the next peak is `GUIDE` × the resolution under the estimate;
3. once that held, the next is 2 × `GUIDE` × the resolution above the held peak (a failure there
   closes the bracket), and so on while the held peak is under the onset force;
4. a search whose estimate misled (a trial failed below a failure's onset: in its hold, as the ramp
   stops, or a limit that fell during the trial) steps down from its upper end by `GUIDED_DESCENT`
   while nothing holds, then bisects.

`held_N` is the largest peak held (0 if none), `stop_reason` the criterion (and its text) of the
smallest failed peak: why the next step up failed.

**One simulation per search.** A search runs on one worker of the study engine's Dask cluster
(`run_search`); its trials after the first continue from a context its earlier trials saved
before their pushes parted (`kernel_drake.sim.continuation.ContinuedRuns`), so each runs only
the end of its rise and its hold. Every trial is kept as a study point (the "simulate"
evaluation's point file, by scenario key) in a `StudyStore`, so a rerun reads the trials on disk
in the search's order and runs only the rest of each search.
"""

from __future__ import annotations

import copy
import math
import time
import uuid
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from kernel_drake.config import attached, read_text
from kernel_drake.experiments.envelope_methods import METHODS, Settings
from kernel_drake.experiments.envelope_report import trials_sentence
from kernel_drake.kinematics import capacity
from kernel_drake.robot.arm import load_arm
from kernel_drake.sim.builder import build_diagram
from kernel_drake.sim.continuation import ContinuedRuns
from kernel_drake.sim.scenario import ScenarioError, load_scenario, loads_scenario
from kernel_drake.studies.evaluations import SIMULATE, run_summary
from kernel_drake.studies.points import (
    PointTask,
    last_line,
    point_key,
    point_result,
    sphere_directions,
    status_of,
    yaml_value,
)
from kernel_drake.studies.runner import STALL_MARGIN_S, Progress, evaluate_tasks
from kernel_drake.systems.pushes import DIRECTIONS_W, push_magnitude_N

FIRST_FACTOR = 1.25  # first peak / static prediction
GUIDE = 0.45  # the first peaks either side of the estimated limit are this × the resolution from it
# next peak / upper end of a search with one push history whose estimate misled, after 2, 3, … failures
# (then halving): the first for a trial that failed in its hold, just past the ramp's transient
GUIDED_DESCENT = (0.996, 0.97, 0.85, 0.6)
# the servo's lag behind a rising push: saturation begins this long after the push passed the limit
SERVO_LAG_S = 0.0025
# next peak / upper end of a search whose trials ramp to their peaks in a fixed time (`ramp_bound`
# False) while no trial has held, after 1, 2, 3, … failures (then halving)
DESCENT_FACTORS = (0.97, 0.85, 0.6)
MIN_PEAK_N = 1.0  # the first peak when the static prediction is 0
CLIMB_FACTOR = 1.05  # a moving method's first peak / what it can reach statically (dynamics' slack)
PAPER_DIRECTIONS = dict(DIRECTIONS_W)  # frontal (−x), below (+z), left (−y)
EVALUATE = SIMULATE.name


def directions(count: int) -> list[tuple[str, list[float]]]:
    """(label, unit vector in W): `count` spread evenly on the sphere, then the paper's three."""
    spread = [(f"sphere{i:03d}", v) for i, v in enumerate(sphere_directions(count))] if count else []
    return spread + [(name, list(v)) for name, v in PAPER_DIRECTIONS.items()]


@dataclass
class ArmCase:
    """An arm: its scenario file, loaded model, start, independent joints and static envelope."""

    name: str
    path: str
    text: str
    arm: object
    q0: np.ndarray
    independent: list
    point_m: list
    motion: capacity.SelfMotion | None = None
    static: capacity.StaticEnvelope | None = None

    @staticmethod
    def load(name: str, path, vectors) -> ArmCase:
        """Load the arm of the scenario file `path` and its static envelope along `vectors` (unit vectors in W);
        raises ScenarioError for more than 2 independent joints."""
        path = str(path)
        scenario = load_scenario(path)
        arm = load_arm(**scenario.arm.model_arguments())
        with attached(path):
            independent = scenario.kernel.independent_indices(arm)
            q0 = scenario.arm.start_q(arm, independent)
        point = list(scenario.pushes[0].point_m) if scenario.pushes else [0.1, 0.0, 0.0]
        case = ArmCase(name, path, read_text(path, error=ScenarioError), arm, q0, independent, point)
        if len(independent) > 2:
            raise ScenarioError(f"kernel.independent_joints: the envelope samples kernel dimensions "
                                f"1 and 2, not {len(independent)}", source=str(path))  # fmt: skip
        case.motion = capacity.self_motion_postures(arm, q0, independent)
        case.static = capacity.best_postures(arm, case.motion, np.asarray(vectors, float), point)
        return case


def _descent(k: int, factors=DESCENT_FACTORS) -> float:
    """The `k`-th descent factor (`factors`, then halving)."""
    return factors[k] if k < len(factors) else 0.5 ** (k - len(factors) + 1)


@dataclass
class Bisection:
    """The search of one arm × method × direction (module docstring); peaks and forces in N."""

    static_N: float  # at q0
    # the failure forces bound the upper end (one push history per search, module docstring); False: a
    # search whose trials ramp to their peaks in a fixed time, bisected on the peaks alone
    ramp_bound: bool = True
    trials: list = field(default_factory=list)  # {peak_N, held, criterion, reason, failure_N[, onset_N]}
    ceiling_N: float | None = None  # a moving method's first peak (module docstring)
    resolution: float = 0.002  # the bracket's goal (fraction of the held peak): where the guided probes go
    lead_N: float = 0.0  # how far the onset force is expected above the limit (module docstring)

    @property
    def held_N(self) -> float:
        """The largest peak held (N; 0 while none)."""
        return max((t["peak_N"] for t in self.trials if t["held"]), default=0.0)

    def upper_N(self) -> float | None:
        """The bracket's upper end (N; None while nothing failed): the smallest failed peak, or with
        `ramp_bound` the smallest failure force when that is lower and above the held peak."""
        failed = self._failed()
        if not failed:
            return None
        hi = min(t["peak_N"] for t in failed)
        upper = min(hi, *(t["failure_N"] for t in failed)) if self.ramp_bound else hi
        return upper if upper > self.held_N else hi

    def converged(self, resolution: float, floor_N: float) -> bool:
        """True when the bracket [held, upper] is at most `resolution` × the held peak or `floor_N` wide."""
        upper = self.upper_N()
        return upper is not None and upper - self.held_N <= max(resolution * self.held_N, floor_N)

    def takes_another(self, settings: Settings) -> bool:
        """True while the search takes another trial: fewer than `settings.steps` and not converged."""
        return len(self.trials) < settings.steps and not self.converged(settings.resolution, settings.floor_N)

    def _failed(self) -> list:
        return [t for t in self.trials if not t["held"]]

    @staticmethod
    def _onset(trial: dict) -> float:
        """A failed trial's onset force (N; its failure force where none is kept)."""
        return trial.get("onset_N", trial["failure_N"])

    def next_peak_N(self) -> float:
        """The peak (N) of the next trial, by the search of the module docstring."""
        failed = self._failed()
        if not self.trials:
            first = FIRST_FACTOR * max(self.static_N, MIN_PEAK_N / FIRST_FACTOR)
            return self.ceiling_N if self.ceiling_N is not None else first
        if not failed:
            return 2.0 * self.held_N
        lo = self.held_N
        if self.ramp_bound:
            return self._guided_peak_N(failed, lo, self.upper_N())
        hi = min(t["peak_N"] for t in failed)
        if lo > 0.0:
            return 0.5 * (lo + hi)
        guide = min(hi, *(t["failure_N"] for t in failed))  # the failure forces guide the descent
        return (guide if guide > lo else hi) * _descent(len(failed) - 1)

    def _guided_peak_N(self, failed: list, lo: float, upper: float) -> float:
        """The next peak (N) of a search with one push history (module docstring, steps 2-4)."""
        step = GUIDE * self.resolution
        onset = min(map(self._onset, failed))
        estimate = onset - self.lead_N  # where the limit is expected
        under = estimate * (1.0 - step)
        # the estimate guides while no trial failed below another's onset (no limit that fell with the trial)
        trusted = not any(t["peak_N"] < self._onset(u) for t in failed for u in failed)
        if lo == 0.0:
            return under if trusted else min(under, upper * _descent(len(failed) - 2, GUIDED_DESCENT))
        if trusted and lo < under < upper:
            return under
        # held at the estimate: the limit is expected just above, and a failure there closes the bracket
        creep = lo * (1.0 + 2.0 * step)
        return creep if trusted and under <= lo < onset and creep < upper else 0.5 * (lo + upper)

    def stop_reason(self) -> str:
        """Why the search stopped: the criterion and reason of the smallest failed peak, or that every peak held."""
        failed = self._failed()
        if not failed:
            return f"held at every peak tried (up to {self.held_N:.4g} N)"
        first = min(failed, key=lambda t: t["peak_N"])
        return f"{first['criterion']}: {first['reason']}"

    def bracket_N(self) -> list:
        """The bracket (N): the largest held peak and the upper end (`upper_N`, None while none failed)."""
        return [self.held_N, self.upper_N()]


def search_rate_N_per_s(static_N: float, method: str, settings: Settings) -> float:
    """The push's rate of rise (N/s) in every trial of a search: the static limit at q0 (`static_N`)
    over the method's ramp (module docstring)."""
    return max(float(static_N), MIN_PEAK_N) / settings.ramp_for(method)


def trial_overrides(case: ArmCase, method: str, vector, peak_N: float, settings: Settings, extra=(), *,
                    rate_N_per_s: float) -> tuple:  # fmt: skip
    """The overrides of the arm's scenario file for one trial: the push rising at `rate_N_per_s`
    (N/s; a search's, `search_rate_N_per_s`) to `peak_N`."""
    m = METHODS[method]
    rate = m.rate_rad_per_s
    rates = () if rate is None else (f"kernel.rate_rad_per_s={yaml_value([float(rate)] * len(case.independent))}",)
    if not any(o.startswith("kernel.law=") for o in m.overrides):
        rates += ("kernel.law=linear",)  # the file may set another law (diagrams/force_aware_push.yaml)
    s, rise_s = settings, float(peak_N) / rate_N_per_s
    push = {"direction": "vector", "vector": [float(x) for x in vector], "peak_N": float(peak_N),
            "start_s": s.start_s, "rise_s": rise_s, "hold_s": s.hold_s, "fall_s": 0.0}  # fmt: skip
    duration_s = s.start_s + rise_s + s.hold_s
    return (f"duration_s={yaml_value(duration_s)}", "stop.criterion=held", *m.overrides, *rates,
            *(f"pushes[0].{k}={yaml_value(v)}" for k, v in push.items()), *extra)  # fmt: skip


def _outcome(result_record: dict, scenario) -> dict:
    """A trial's outcome from its point file: held, or the criterion, its text, the failure force and
    the onset force (module docstring)."""
    status, summary = result_record["status"], result_record["summary"]
    if status == "ok":
        return {"held": True, "criterion": "", "reason": "", "failure_N": math.inf, "onset_N": math.inf}
    stop = (summary or {}).get("stats", {}).get("stopped_early") or {}
    at_s, began_s = stop.get("at_s"), stop.get("began_s", stop.get("at_s"))
    push = scenario.pushes[0]
    failure = push_magnitude_N(push, at_s) if at_s is not None else 0.0
    onset = push_magnitude_N(push, began_s) if began_s is not None else 0.0
    criterion = stop.get("criterion", status)
    return {"held": False, "criterion": criterion, "reason": stop.get("reason", result_record["reason"]),
            "failure_N": failure, "onset_N": onset}  # fmt: skip


def _task(case, overrides: tuple):
    scenario = loads_scenario(case.text, source=case.path, overrides=overrides)
    key = point_key(scenario, EVALUATE)
    return scenario, PointTask(key, case.text, case.path, overrides, EVALUATE, SIMULATE.function,
                               wall_budget_s=scenario.stop.max_wall_time_s)  # fmt: skip


class CaseFile(NamedTuple):
    """What a worker needs of an `ArmCase` to make its trials: the scenario file and the independent joints."""

    name: str
    path: str
    text: str
    independent: list


@dataclass(frozen=True)
class SearchTask:
    """One search, run on a worker (`run_search`): the arm's file, the method, the direction (unit,
    W), the search so far (its trials on disk), the settings and the extra overrides."""

    case: CaseFile
    method: str
    vector: list
    bisection: Bisection
    settings: Settings
    extra: tuple
    wall_budget_s: float  # the longest it may run: its trials' wall-time budgets
    index: int = 0  # its place among the searches the client sent


def _trial_result(runs: ContinuedRuns | None, case: CaseFile, overrides: tuple):
    """Run one trial (continued from `runs`' saved contexts, or `runs` made for it when None):
    (its point result as `run_point` gives it, its scenario, the time it continued from, s; the runs)."""
    start = time.perf_counter()
    scenario, task = _task(case, overrides)
    runs = runs or ContinuedRuns(scenario)
    run, from_s = runs.run(scenario)
    summary = run_summary(run)
    return point_result(task, *status_of(summary), summary, None, start_s=start), scenario, from_s, runs


def run_search(task: SearchTask) -> dict:
    """The rest of a search on one worker: its trials, each continued from the saved contexts of the
    search's earlier trials (`kernel_drake.sim.continuation`); {"trials": the search's trials,
    "points": each new trial's point result, "error": why it stopped short (None)}."""
    bisection, settings = copy.deepcopy(task.bisection), task.settings
    rate = search_rate_N_per_s(bisection.static_N, task.method, settings)
    runs, points = None, []
    try:
        while bisection.takes_another(settings):
            peak = bisection.next_peak_N()
            overrides = trial_overrides(
                task.case, task.method, task.vector, peak, settings, task.extra, rate_N_per_s=rate
            )
            result, scenario, from_s, runs = _trial_result(runs, task.case, overrides)
            points.append(result)
            bisection.trials.append(
                {"peak_N": peak, **_outcome(result["record"], scenario), "continued_from_s": from_s}
            )
    except Exception as error:  # a trial that cannot be built or run: the search stops, what ran is kept
        return {"trials": bisection.trials, "points": points, "error": last_line(error)}
    return {"trials": bisection.trials, "points": points, "error": None}


def _replay(row: Search, store, settings: Settings, extra) -> int:
    """Append the trials of `row`'s search that are on disk, in the order the search takes them;
    returns how many."""
    count, b = 0, row.bisection
    while b.takes_another(settings):
        peak = b.next_peak_N()
        scenario, task = _task(row.case, row.trial(peak, settings, extra))
        store.check_replaceable(task.key)  # a trial's file that is a FIFO or a link: refused, never written over
        if not store.done(task.key):
            break
        b.trials.append({"peak_N": peak, **_outcome(store.read(task.key)[0], scenario), "continued_from_s": None})
        count += 1
    return count


@dataclass
class Search:
    """One row of the envelope while it is searched."""

    case: ArmCase
    method: str
    label: str
    index: int  # the direction's index in the case's static envelope
    vector: list
    bisection: Bisection

    def task(self, settings: Settings, extra=(), *, index: int = 0) -> SearchTask:
        """The rest of this search as a worker's task (`run_search`)."""
        c = self.case
        budget = (
            settings.steps * _task(c, self.trial(self.bisection.next_peak_N(), settings, extra))[0].stop.max_wall_time_s
        )
        return SearchTask(CaseFile(c.name, c.path, c.text, list(c.independent)), self.method, list(self.vector),
                          self.bisection, settings, tuple(extra), budget, index)  # fmt: skip

    def trial(self, peak_N: float, settings: Settings, extra=()) -> tuple:
        """The overrides of this search's trial to `peak_N` (N), at its push's rate (`trial_overrides`)."""
        return trial_overrides(self.case, self.method, self.vector, peak_N, settings, extra,
                               rate_N_per_s=search_rate_N_per_s(self.bisection.static_N, self.method, settings))  # fmt: skip


DEFAULT_SETTINGS = Settings()


def searches(cases, methods, labelled, settings: Settings = DEFAULT_SETTINGS) -> list[Search]:
    """One `Search` per arm case × method × labelled direction, its bisection started from the static
    limits (N) toward a bracket of `settings.resolution`, its estimate led by the servo's lag at its rate."""
    rows = []
    for case in cases:
        for method in methods:
            moves, reaches = METHODS[method].moves, METHODS[method].reaches
            for i, (label, vector) in enumerate(labelled):
                reach_N = case.static.best_N[i] if reaches == "best" else case.static.climb_N[i]
                ceiling = CLIMB_FACTOR * float(reach_N) if moves else None
                static = float(case.static.at_q0_N[i])
                lead = search_rate_N_per_s(static, method, settings) * SERVO_LAG_S
                bisection = Bisection(static, ceiling_N=ceiling, resolution=settings.resolution, lead_N=lead)
                rows.append(Search(case, method, label, i, vector, bisection))
    return rows


def check_trials(rows: list[Search], settings: Settings, extra=()) -> None:
    """Build the first trial of every arm × method here (ScenarioError, one line, if one cannot be
    built), so that a bad input fails before the cluster starts, not as a column of invalid trials."""
    seen = set()
    for r in rows:
        if (r.case.name, r.method) in seen:
            continue
        seen.add((r.case.name, r.method))
        build_diagram(_task(r.case, r.trial(r.bisection.next_peak_N(), settings, extra))[0])


def run_searches(client, store, rows: list[Search], settings: Settings, *, extra=(), log=print) -> tuple[int, int, int]:
    """Every search to its bracket (or `settings.steps` trials): the trials on disk in `store` first,
    then the rest of each open search as one task on the cluster (`run_search`), its trials written
    to `store` as it finishes, with the study engine's progress; returns how many trials ran, how
    many were on disk and how many of those that ran continued a saved context."""
    reused = sum(_replay(r, store, settings, extra) for r in rows)
    open_rows = [r for r in rows if r.bisection.takes_another(settings)]
    # the longest first: the searches whose next push rises longest (the moving methods' far ceilings) start
    # first, so that no worker is left with one of them at the end while the others idle
    open_rows.sort(
        key=lambda r: -r.bisection.next_peak_N() / search_rate_N_per_s(r.bisection.static_N, r.method, settings)
    )
    tasks = [r.task(settings, extra, index=i) for i, r in enumerate(open_rows)]
    ran, errors = [0], []

    def keep(result) -> None:
        row = open_rows[result["index"]]
        for point in result["points"]:
            store.check_replaceable(point["record"]["key"])
            store.write_point(point)
        row.bisection.trials[:] = result["trials"]
        ran[0] += len(result["points"])
        if result["error"]:
            errors.append(f"{row.case.name} {row.method} {row.label}: {result['error']}")

    if tasks:
        progress = Progress(len(tasks), label="searches", unit="searches")
        keys = [f"search-{uuid.uuid4().hex}" for _ in tasks]  # a search's result is not reused from the cluster
        try:
            evaluate_tasks(client, _indexed_search, tasks, keys, keep, failed=_failed_search,
                           status=lambda r: "error" if r["error"] else "ok", progress=progress,
                           timeout_s=max(t.wall_budget_s for t in tasks) + STALL_MARGIN_S)  # fmt: skip
        finally:
            progress.close()
    for line in errors:
        log(f"a search stopped short: {line}")
    continued = sum(t.get("continued_from_s") not in (None, 0.0) for r in rows for t in r.bisection.trials)
    total = sum(len(r.bisection.trials) for r in rows)
    log(f"{len(rows)} searches: {trials_sentence(total, ran[0], reused, continued)}")
    return ran[0], reused, continued


def _indexed_search(task: SearchTask) -> dict:
    """`run_search`, its result with the task's index (for the client to find its row)."""
    return {**run_search(task), "index": task.index}


def _failed_search(task: SearchTask, reason: str) -> dict:
    """A search whose task raised outside `run_search`'s guard or whose worker died: nothing more ran."""
    return {"trials": list(task.bisection.trials), "points": [], "error": reason, "index": task.index}


def row_record(row: Search) -> dict:
    """The envelope.json row of a search."""
    s, b = row.case.static, row.bisection
    return {"arm": row.case.name, "method": row.method, "direction_label": row.label,
            "direction": [float(x) for x in row.vector], "static_q0_N": float(s.at_q0_N[row.index]),
            "static_best_N": float(s.best_N[row.index]), "static_climb_N": float(s.climb_N[row.index]),
            "static_climb_offset_rad": float(s.climb_offset_rad[row.index]), "held_N": b.held_N, "stop_reason": b.stop_reason(),
            "bracket_N": b.bracket_N(),
            "trials": [{**t, **({"failure_N": None, "onset_N": None} if t["held"] else {})} for t in b.trials]}  # fmt: skip
