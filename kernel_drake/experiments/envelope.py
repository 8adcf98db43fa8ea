"""The simulated force envelope: per push direction, the largest peak push the arm *holds*.

**Held** is the scenario's named stop criterion ``stop.criterion: held`` (`kernel_drake.systems.watchdog`:
deviation from the theoretical tool pose ≤ 5 mrad and ≤ 2 mm, no torque saturation longer than
10 ms, no hold or limit stop of the trajectory source). A trial is one run of the arm's scenario
file with `pushes[0]` a quasi-static ramp along the direction — 0 until `start_s`, rising
linearly over `ramp_s` to the trial's peak, held for `hold_s` — and the method's kernel settings
(`METHODS`, overrides of the file); it holds when it runs to its end, and when it stops the
criterion that stopped it and the push at that instant (the *failure force*) are kept.

**The search** (`Bisection`), per arm × method × direction, until its bracket [largest held
peak, upper end] is at most `Settings.resolution` (0.2 %) of the held peak wide, or
`Settings.floor_N` (for a limit near 0), or after `Settings.steps` trials — so the held force is
measured to that resolution whatever the first trial and the descent's factors:

1. the first peak is `FIRST_FACTOR` × the static prediction at q0 (`kernel_drake.kinematics.capacity`);
   while no trial has failed the next peak doubles;
2. after a failure the bracket is [largest held peak, smallest failed peak]; the ramp being
   quasi-static, a trial that failed at force F bounds the limit by F too, so the upper end is
   min(smallest failed peak, smallest failure force) and the next peak its midpoint with the lower
   end — or, while nothing has held yet, `DESCENT_FACTORS` × that upper end.

A method whose posture moves with the push (`Method.moves`: the force-aware law) is searched
otherwise: its limit depends on how fast the push grows, so a failure force is no bound (a trial
ramped faster fails later: the 10 ms saturation allowance spans more force, and a ramp to a lower
peak fails at that peak), and it can gain at most what ascent along the self-motion reaches (the
static climb, `capacity.StaticEnvelope.climb_N`; the planned law, what its path reaches: at most
the best posture, `best_N`). Its first peak is `STILL_FACTOR` × the static
limit at q0 — where holding still's search ends: a law no worse than holding still holds it —,
the bracket's upper end `CLIMB_FACTOR` × that static reach until a trial fails, then the smallest
failed peak, and the next peak the bracket's midpoint (the descent above while nothing held).
Their trials ramp more slowly (`Settings.moving_ramp_s`, default 3 s; `force-envelope --moving-ramp`):
the quasi-static limit of the methods that do not move with the push does not depend on the ramp,
the moving law's does (it has the ramp's time to self-move, the force-aware law at ≤ 0.5 rad/s, the planned law at ≤ 1 rad/s).

`held_N` is the largest peak held (0 if none), `stop_reason` the criterion (and its text) of the
smallest failed peak: why the next step up failed. Each round of trials (one per open search) is
a batch of study points (`kernel_drake.studies.points.run_point`, the "simulate" evaluation) run on
the study engine's Dask cluster and kept in a `StudyStore` by scenario key, so a rerun reuses them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from kernel_drake.config import attached, read_text
from kernel_drake.experiments.envelope_methods import METHODS, Settings
from kernel_drake.kinematics import capacity
from kernel_drake.robot.arm import load_arm
from kernel_drake.sim.builder import build_diagram
from kernel_drake.sim.scenario import ScenarioError, load_scenario, loads_scenario
from kernel_drake.studies.evaluations import SIMULATE
from kernel_drake.studies.points import PointTask, point_key, sphere_directions, yaml_value
from kernel_drake.studies.runner import Progress, evaluate_points
from kernel_drake.studies.store import ran_sentence
from kernel_drake.systems.pushes import DIRECTIONS_W, push_magnitude_N

FIRST_FACTOR = 1.25  # first peak / static prediction
# next peak / upper end while no trial has held, after 1, 2, 3, … failures (then halving): the first
# just under the failure force of a quasi-static ramp, the next ones for a limit that fell during the
# trial (a self-motion into a weaker posture)
DESCENT_FACTORS = (0.97, 0.85, 0.6)
MIN_PEAK_N = 1.0  # the first peak when the static prediction is 0
STILL_FACTOR = 0.99  # a moving method's first peak / static limit at q0 (holding still holds ~0.99×)
CLIMB_FACTOR = 1.05  # a moving method's upper end before any failure / static climb (dynamics' slack)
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


@dataclass
class Bisection:
    """The search of one arm × method × direction (module docstring); peaks and forces in N."""

    static_N: float  # at q0
    ramp_bound: bool = True  # the failure forces bound the bisection's upper end (module docstring)
    trials: list = field(default_factory=list)  # {peak_N, held, criterion, reason, failure_N}
    ceiling_N: float | None = None  # a moving method's upper end before any failure (module docstring)

    @property
    def held_N(self) -> float:
        """The largest peak held (N; 0 while none)."""
        return max((t["peak_N"] for t in self.trials if t["held"]), default=0.0)

    def upper_N(self) -> float | None:
        """The bracket's upper end (N; None while nothing failed): the smallest failed peak, or for a
        method that does not move with the push the smallest failure force below it when that is
        above the held peak (module docstring)."""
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

    def _failed(self) -> list:
        return [t for t in self.trials if not t["held"]]

    def next_peak_N(self) -> float:
        """The peak (N) of the next trial, by the search of the module docstring."""
        failed = self._failed()
        if not failed and self.ceiling_N is not None:  # a moving method (module docstring)
            if not self.trials:
                return STILL_FACTOR * max(self.static_N, MIN_PEAK_N)
            hi = self.ceiling_N if self.held_N < self.ceiling_N else 2.0 * self.held_N
            return 0.5 * (self.held_N + hi)
        if not failed:
            return max(self.held_N * 2.0, FIRST_FACTOR * max(self.static_N, MIN_PEAK_N / FIRST_FACTOR))
        hi = min(t["peak_N"] for t in failed)
        upper = min(hi, *(t["failure_N"] for t in failed))
        lo = self.held_N
        if upper <= lo:  # a failure force below a held peak (dynamics): plain bisection
            upper = hi
        if lo > 0.0:
            return 0.5 * (lo + (upper if self.ramp_bound else hi))
        k = len(failed) - 1
        return upper * (DESCENT_FACTORS[k] if k < len(DESCENT_FACTORS) else 0.5 ** (k - len(DESCENT_FACTORS) + 1))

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


def trial_overrides(case: ArmCase, method: str, vector, peak_N: float, settings: Settings, extra=()) -> tuple:
    """The overrides of the arm's scenario file for one trial."""
    m = METHODS[method]
    rate = m.rate_rad_per_s
    rates = () if rate is None else (f"kernel.rate_rad_per_s={yaml_value([float(rate)] * len(case.independent))}",)
    if not any(o.startswith("kernel.law=") for o in m.overrides):
        rates += ("kernel.law=linear",)  # the file may set another law (diagrams/force_aware_push.yaml)
    s, ramp_s = settings, settings.ramp_for(method)
    push = {"direction": "vector", "vector": [float(x) for x in vector], "peak_N": float(peak_N),
            "start_s": s.start_s, "rise_s": ramp_s, "hold_s": s.hold_s, "fall_s": 0.0}  # fmt: skip
    duration_s = s.start_s + ramp_s + s.hold_s
    return (f"duration_s={yaml_value(duration_s)}", "stop.criterion=held", *m.overrides, *rates,
            *(f"pushes[0].{k}={yaml_value(v)}" for k, v in push.items()), *extra)  # fmt: skip


def _outcome(result_record: dict, scenario) -> dict:
    """A trial's outcome from its point file: held, or the criterion, its text and the failure force."""
    status, summary = result_record["status"], result_record["summary"]
    if status == "ok":
        return {"held": True, "criterion": "", "reason": "", "failure_N": math.inf}
    stop = (summary or {}).get("stats", {}).get("stopped_early") or {}
    at_s = stop.get("at_s")
    failure = push_magnitude_N(scenario.pushes[0], at_s) if at_s is not None else 0.0
    criterion = stop.get("criterion", status)
    return {"held": False, "criterion": criterion, "reason": stop.get("reason", result_record["reason"]),
            "failure_N": failure}  # fmt: skip


def _task(case: ArmCase, overrides: tuple):
    scenario = loads_scenario(case.text, source=case.path, overrides=overrides)
    key = point_key(scenario, EVALUATE)
    return scenario, PointTask(key, case.text, case.path, overrides, EVALUATE, SIMULATE.function,
                               wall_budget_s=scenario.stop.max_wall_time_s)  # fmt: skip


def run_round(client, store, pending: list, *, label: str | None = None) -> tuple[list, int, int]:
    """Evaluate one trial per pending search: `pending` holds (case, overrides, …); returns the
    outcomes in order, how many ran and how many were on disk. Points on disk in `store` are read,
    the others run on the cluster (with the study engine's progress display, labelled `label`, if given)."""
    tasks = [_task(case, overrides) for case, overrides, *_ in pending]
    for _, task in tasks:
        store.check_replaceable(task.key)  # a trial's file that is a FIFO or a link: refused, never written over
    done = [store.done(task.key) for _, task in tasks]
    unique = list({task.key: task for (_, task), on_disk in zip(tasks, done) if not on_disk}.values())
    if unique:
        progress = Progress(len(unique), label=label, unit="trials") if label else None
        try:
            evaluate_points(client, unique, store.write_point, progress=progress)
        finally:
            if progress is not None:
                progress.close()
    return [_outcome(store.read(task.key)[0], scenario) for scenario, task in tasks], len(unique), sum(done)


@dataclass
class Search:
    """One row of the envelope while it is searched."""

    case: ArmCase
    method: str
    label: str
    index: int  # the direction's index in the case's static envelope
    vector: list
    bisection: Bisection


def searches(cases, methods, labelled) -> list[Search]:
    """One `Search` per arm case × method × labelled direction, its bisection started from the static limits (N)."""
    rows = []
    for case in cases:
        for method in methods:
            moves, reaches = METHODS[method].moves, METHODS[method].reaches
            for i, (label, vector) in enumerate(labelled):
                reach_N = case.static.best_N[i] if reaches == "best" else case.static.climb_N[i]
                ceiling = CLIMB_FACTOR * float(reach_N) if moves else None
                bisection = Bisection(float(case.static.at_q0_N[i]), ramp_bound=not moves, ceiling_N=ceiling)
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
        overrides = trial_overrides(r.case, r.method, r.vector, r.bisection.next_peak_N(), settings, extra)
        build_diagram(_task(r.case, overrides)[0])


def run_searches(client, store, rows: list[Search], settings: Settings, *, extra=(), log=print) -> tuple[int, int]:
    """`settings.steps` rounds of trials, one per search per round, on the cluster; returns how many ran
    and how many were on disk."""
    ran = reused = 0
    for step in range(settings.steps):
        open_rows = [r for r in rows if not r.bisection.converged(settings.resolution, settings.floor_N)]
        if not open_rows:
            break
        peaks = [r.bisection.next_peak_N() for r in open_rows]
        pending = [(r.case, trial_overrides(r.case, r.method, r.vector, peak, settings, extra))
                   for r, peak in zip(open_rows, peaks)]  # fmt: skip
        label = f"step {step + 1} of at most {settings.steps}"
        outcomes, count, on_disk = run_round(client, store, pending, label=label)
        ran, reused = ran + count, reused + on_disk
        for row, peak, outcome in zip(open_rows, peaks, outcomes):
            row.bisection.trials.append({"peak_N": peak, **outcome})
        held = sum(o["held"] for o in outcomes)
        log(f"{label}: {ran_sentence(len(outcomes), count, on_disk)}, {held} held, {len(outcomes) - held} failed")
    return ran, reused


def row_record(row: Search) -> dict:
    """The envelope.json row of a search."""
    s, b = row.case.static, row.bisection
    return {"arm": row.case.name, "method": row.method, "direction_label": row.label,
            "direction": [float(x) for x in row.vector], "static_q0_N": float(s.at_q0_N[row.index]),
            "static_best_N": float(s.best_N[row.index]), "static_climb_N": float(s.climb_N[row.index]),
            "static_climb_offset_rad": float(s.climb_offset_rad[row.index]), "held_N": b.held_N, "stop_reason": b.stop_reason(),
            "bracket_N": b.bracket_N(),
            "trials": [{**t, "failure_N": None if t["held"] else t["failure_N"]} for t in b.trials]}  # fmt: skip
