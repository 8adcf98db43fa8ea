"""Runs of one built diagram that differ only in their pushes' profiles and their duration, each
continued from a context saved in an earlier run that pushed the same way until then.

A force-envelope search (`kernel_drake.experiments.envelope`) runs trials whose pushes rise at one
rate and stop rising at different peaks: until the smaller peak, two trials are the same run. So
`ContinuedRuns.run(scenario)` starts from the latest saved context, of any earlier run, whose
time is before the two runs' push histories part (`agreement_s`), sets the pushes' profiles
(`kernel_drake.systems.pushes.PushSource.set_profile`) and advances from there; the watchdog
continues with what it held then (`Watchdog.recall`). The saved contexts carry the logs so far,
so the `Run` is the whole run from t = 0, as `run_built` would return it: with the fixed-step
integrator of the scenarios (steps at the servo samples) the same steps, the same sums, bit for
bit where the two pushes are the same numbers; else to the rounding of the push
(`tests/sim/test_continuation.py`).

A context is saved every `SAVE_EVERY_S` of simulated time; a logger that sampled that instant
samples it again as the continued run initializes, and the repeat is dropped. A scenario that is
not the built one but for its pushes' profiles and duration, or whose run holds state outside the
context (realistic sensor noise drawn for the duration, a breakaway contact), runs from t = 0
(`continuable`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.systems.analysis import ApplySimulatorConfig, InitializeParams, Simulator

from kernel_drake.sim.builder import advance_watched, build_diagram, make_simulator, read_plant_context, run_built
from kernel_drake.sim.results import Run
from kernel_drake.sim.scenario import Scenario, as_dict
from kernel_drake.systems.pushes import PROFILE_FIELDS, Profile
from kernel_drake.systems.watchdog import Watchdog

SAVE_EVERY_S = 0.05  # a saved context every this much simulated time
SAME_RATE = 1e-12  # two rises of one rate: their rates (N/s) agree to this, relatively
_RESUME = InitializeParams(suppress_initialization_events=True)  # the run began: no initialization again


def agreement_s(a: Profile, b: Profile) -> float:
    """Until when (s) two push profiles give the same force: forever if equal; until the end of
    the shorter rise if they start together and rise at one rate; else until the earlier start."""
    if a == b:
        return math.inf
    if a.start_s != b.start_s or min(a.rise_s, b.rise_s) <= 0.0:
        return min(a.start_s, b.start_s)
    rate_a, rate_b = a.peak_N / a.rise_s, b.peak_N / b.rise_s
    if abs(rate_a - rate_b) > SAME_RATE * max(abs(rate_a), abs(rate_b)):
        return a.start_s
    return a.start_s + min(a.rise_s, b.rise_s)


def _runs_agree_s(a: tuple, b: tuple) -> float:
    """Until when (s) two runs' pushes (their `Profile`s, push by push) give the same forces."""
    return min(map(agreement_s, a, b), default=math.inf)


def _counts(simulator: Simulator, before: tuple) -> tuple[int, int]:
    """The run's integrator steps and derivative evaluations: `before` (those of the saved context's
    run until then) plus the simulator's own."""
    integrator = simulator.get_integrator()
    return before[0] + integrator.get_num_steps_taken(), before[1] + integrator.get_num_derivative_evaluations()


def _profiles(scenario: Scenario) -> tuple[Profile, ...]:
    return tuple(Profile.of(p) for p in scenario.pushes)


def _shape(scenario: Scenario) -> dict:
    """The scenario without what a continued run may change: its pushes' profiles and duration."""
    data = as_dict(scenario)
    data.pop("duration_s")
    for push in data["pushes"]:
        for name in PROFILE_FIELDS:
            push.pop(name)
    return data


@dataclass
class Saved:
    """A context saved during a run: its time (s), the run's push profiles, the watchdog's memory and
    the integrator's counts until then."""

    t_s: float
    context: object
    profiles: tuple
    memory: float | None
    steps: int
    evaluations: int


class ContinuedRuns:
    """Runs of `build_diagram(base)` for scenarios that differ from `base` only in their pushes'
    profiles and duration (module docstring); `run(scenario)` returns (the Run, the time it
    continued from, s; 0 for a run from the start)."""

    def __init__(self, base: Scenario):
        self._base, self._shape = base, _shape(base)
        self._diagram, self._handles = build_diagram(base)
        self._pushes = self._handles.push
        self._start = make_simulator(base, self._diagram, self._handles).get_context().Clone()
        self._saved: list[Saved] = []

    def continuable(self, scenario: Scenario) -> bool:
        """Whether `scenario` may continue a saved context (module docstring)."""
        hardware, extra = self._handles.hardware, self._handles.extra
        noisy = any(getattr(s, "random", False) for s in hardware.systems.values())
        return not noisy and "breakaway" not in extra and _shape(scenario) == self._shape

    def _latest(self, scenario: Scenario) -> Saved | None:
        """The latest saved context from which `scenario`'s run is the same run (None: none)."""
        profiles = _profiles(scenario)
        valid = [s for s in self._saved if s.t_s <= _runs_agree_s(s.profiles, profiles) and s.t_s < scenario.duration_s]
        return max(valid, key=lambda s: s.t_s, default=None)

    def run(self, scenario: Scenario) -> tuple[Run, float]:
        """Run `scenario` (module docstring): from the latest saved context it continues, else from t = 0."""
        if not self.continuable(scenario):  # its own diagram, as `simulate` runs it (a breakaway's monitor too)
            return run_built(scenario, *build_diagram(scenario)), 0.0
        saved = self._latest(scenario)
        context = (saved.context if saved is not None else self._start).Clone()
        for i, push in enumerate(scenario.pushes):
            self._pushes.set_profile(self._pushes.GetMyMutableContextFromRoot(context), i, push)
        simulator = Simulator(self._diagram, self._start.Clone())
        ApplySimulatorConfig(scenario.simulator.drake(), simulator)  # it sets the context's time to 0
        simulator.reset_context(context)
        read_plant_context(self._handles, simulator.get_mutable_context())
        watchdog = Watchdog(self._diagram, self._handles, scenario.stop)
        if saved is not None:
            watchdog.recall(saved.memory)
        before = (saved.steps, saved.evaluations) if saved is not None else (0, 0)
        simulator.set_monitor(self._saving(watchdog, simulator, _profiles(scenario), before))
        try:
            stats = advance_watched(
                simulator, watchdog, scenario.duration_s, initialize=_RESUME if saved is not None else None
            )
        finally:  # the monitor refers to the simulator: a cycle through C++ that Python's collector cannot see
            simulator.clear_monitor()
        if saved is not None:
            self._drop_repeated_sample(simulator.get_mutable_context(), saved.t_s)
        steps, evaluations = _counts(simulator, before)
        stats = {"steps": steps, "derivative_evaluations": evaluations, **stats}
        run = Run.from_simulation(scenario, self._diagram, self._handles, simulator, stats=stats)
        return run, saved.t_s if saved is not None else 0.0

    def _saving(self, watchdog: Watchdog, simulator: Simulator, profiles: tuple, before: tuple):
        """The simulator's monitor: the watchdog, and a saved context every `SAVE_EVERY_S` it passes."""
        t0 = simulator.get_context().get_time()
        next_s = [t0 + SAVE_EVERY_S if t0 > 0.0 else 0.0]

        def monitor(root_context):
            status = watchdog(root_context)
            t = root_context.get_time()
            if not watchdog.stop and t >= next_s[0] - 1e-9 and not self._has(t, profiles):
                self._saved.append(
                    Saved(t, root_context.Clone(), profiles, watchdog.memory(), *_counts(simulator, before))
                )
                next_s[0] = t + SAVE_EVERY_S
            return status

        return monitor

    def _sinks(self) -> list:
        """The diagram's loggers (`VectorLogSink`s), each once."""
        sinks = {}
        for logger in self._handles.loggers.values():
            sink = getattr(logger, "sink", logger)  # a SignalLogger's shared sink, or a logger of its own
            sinks[id(sink)] = sink
        return list(sinks.values())

    def _drop_repeated_sample(self, root_context, t_s: float) -> None:
        """Each logger that sampled `t_s` in the saved context sampled it again as the continued run
        initialized (Drake publishes the events due at the start): keep one of the two equal samples."""
        for sink in self._sinks():
            log = sink.FindMutableLog(root_context)
            times = log.sample_times()
            repeated = np.flatnonzero((times[1:] == times[:-1]) & (times[1:] == t_s))
            if not len(repeated):
                continue
            times, data = times.copy(), log.data().copy()
            keep = np.delete(np.arange(len(times)), repeated + 1)
            log.Clear()
            for k in keep:
                log.AddData(times[k], data[:, k])

    def _has(self, t_s: float, profiles: tuple) -> bool:
        """Whether a context of the same run at `t_s` is saved already."""
        return any(abs(s.t_s - t_s) < 1e-9 and t_s <= _runs_agree_s(s.profiles, profiles) for s in self._saved)
