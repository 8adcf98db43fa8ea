"""The most force the arm can press with along the contact normal, by the envelope's search.

A trial is one run of a press scenario (a `task:` with a contact world) whose force profile is a
single ramp, from contact to the trial's peak over `ramp_s`, then held for `hold_s`. It *holds*
when the run reaches its end, no joint's torque stays saturated longer than
`MAX_SATURATION_S` (the envelope's `held` allowance) and the contact force at the end is within
`FORCE_BAND` of the peak; its *failure force* is the contact's normal force (ContactResults) at
the start of the first longer saturation. The peaks follow the envelope's `Bisection`
(`kernel_drake.experiments.envelope`) from the static limit along the normal at the start
(`kernel_drake.kinematics.capacity`, the reaction −a_W at the tool point), until the bracket is at
most `resolution` of the held peak wide or after `steps` trials.

With a contact surface the static limit of a push is not the press's limit: friction at the tip
carries a tangential share of the load, so the joints see a different wrench than a push along −a_W.
"""

from dataclasses import dataclass

import numpy as np

from kernel_drake.experiments.contact import contact_profile, surface_normal_W
from kernel_drake.experiments.envelope import Bisection
from kernel_drake.kinematics import capacity
from kernel_drake.sim.builder import build_diagram, run_built
from kernel_drake.sim.scenario import load_scenario
from kernel_drake.systems.force_task import MAX_FORCE_N

MAX_SATURATION_S = 0.01
FORCE_BAND = 0.05


@dataclass(frozen=True)
class PressTrialSettings:
    """A trial's profile and the search's end."""

    ramp_s: float = 3.0
    hold_s: float = 0.5
    resolution: float = 0.05
    steps: int = 8


DEFAULT_SETTINGS = PressTrialSettings()


def static_press_limits_N(scenario) -> dict:
    """The static limits along the reaction −a_W at the tool point: at q0, the best on the self-motion
    and what ascent from q0 reaches (N)."""
    _, handles = build_diagram(scenario)
    arm = handles.arm
    point = arm.tool_frame.GetFixedPoseInBodyFrame().translation()
    motion = capacity.self_motion_postures(arm, handles.q0, scenario.kernel.independent_indices(arm))
    envelope = capacity.best_postures(arm, motion, [-surface_normal_W(scenario)], point)
    return {"at_q0_N": float(envelope.at_q0_N[0]), "best_N": float(envelope.best_N[0]),
            "climb_N": float(envelope.climb_N[0])}  # fmt: skip


def longest_saturation_start(t_s, saturated, allowance_s: float = MAX_SATURATION_S):
    """The index where the first stretch of any joint's saturation longer than `allowance_s` starts; None if none."""
    any_saturated = np.asarray(saturated).any(axis=1)
    start = None
    for i, flag in enumerate(any_saturated):
        if flag and start is None:
            start = i
        elif not flag:
            start = None
        if start is not None and t_s[i] - t_s[start] > allowance_s:
            return start
    return None


def press_trial(path, peak_N: float, settings: PressTrialSettings, overrides=()) -> dict:
    """One trial (module docstring): {peak_N, held, criterion, reason, failure_N, final_N}."""
    duration = 0.3 + settings.ramp_s + settings.hold_s  # the approach of 2 mm at 10 mm/s, then the profile
    phase = f"[{{force_N: {peak_N}, ramp_s: {settings.ramp_s}, hold_s: {settings.hold_s}}}]"
    scenario = load_scenario(path, overrides=[*overrides, f"duration_s={duration}", f"task.phases={phase}"])
    diagram, handles = build_diagram(scenario)
    run = run_built(scenario, diagram, handles)
    force = contact_profile(run, scenario, handles.source, handles.arm)["force_N"]
    stopped = run.stats["stopped_early"]
    start = longest_saturation_start(run.t_s, run.saturated)
    final = float(force[-1])
    if stopped:
        criterion, reason = stopped["criterion"], stopped["reason"]
    elif start is not None:
        criterion, reason = (
            "saturation",
            f"a joint saturated longer than {MAX_SATURATION_S:g} s at {run.t_s[start]:.3g} s",
        )
    elif abs(final - peak_N) > FORCE_BAND * peak_N:
        criterion, reason = "force", f"the contact force {final:.4g} N is not the peak {peak_N:.4g} N"
    else:
        criterion, reason = None, ""
    failure = float(force[start]) if start is not None else final
    return {"peak_N": peak_N, "held": criterion is None, "criterion": criterion, "reason": reason,
            "failure_N": failure, "final_N": final}  # fmt: skip


def press_limit(path, settings: PressTrialSettings = DEFAULT_SETTINGS, overrides=(), log=print) -> dict:
    """The search (module docstring) for the scenario file `path` with `overrides`: {static limits,
    held_N, bracket_N, stop_reason, trials}."""
    static = static_press_limits_N(load_scenario(path, overrides=list(overrides)))
    search = Bisection(static["at_q0_N"], ramp_bound=False)
    for _ in range(settings.steps):
        peak = min(search.next_peak_N(), MAX_FORCE_N)  # the task's largest force
        if search.held_N >= MAX_FORCE_N:
            break
        trial = press_trial(path, peak, settings, overrides)
        search.trials.append(trial)
        log(f"  {trial['peak_N']:.1f} N: {'held' if trial['held'] else trial['reason']}")
        if search.converged(settings.resolution, 1.0):
            break
    return {**static, "held_N": search.held_N, "bracket_N": search.bracket_N(), "stop_reason": search.stop_reason(),
            "trials": search.trials}  # fmt: skip
