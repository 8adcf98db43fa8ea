"""Runs continued from a saved context (`kernel_drake.sim.continuation`): the same run as from t = 0
— the same samples, the joint angles and torques to the push's rounding, the same stop — for
pushes that rise at one rate to other peaks; a scenario that differs in anything else runs from
t = 0; when two push profiles part."""

import math

import numpy as np
import pytest

from kernel_drake.kinematics import capacity
from kernel_drake.robot.arm import load_arm
from kernel_drake.sim.builder import simulate
from kernel_drake.sim.continuation import ContinuedRuns, agreement_s
from kernel_drake.sim.scenario import load_scenario
from kernel_drake.systems.pushes import Profile

from helpers import DIAGRAMS

BASE = DIAGRAMS / "paper_frontal_push.yaml"
RATE_OF_STATIC = 1.0 / 0.6  # the push rises at the static limit over 0.6 s, as in an envelope search


STILL = ("kernel.rate_rad_per_s=[0.0]", "kernel.period_s=0.0")
# the pseudo-inverse baseline: its anchors logged at every servo sample, so at every saved instant
PSEUDOINVERSE = ("kernel.method=pseudoinverse", "kernel.period_s=0.0", "kernel.task_gain_per_s=20.0",
                 "kernel.feedback=measured")  # fmt: skip


def _scenario(peak_N: float, rate_N_per_s: float, *extra: str, method=STILL):
    rise_s = peak_N / rate_N_per_s
    return load_scenario(BASE, overrides=[
        f"duration_s={0.1 + rise_s + 0.1}", "pushes[0].start_s=0.1", f"pushes[0].rise_s={rise_s}",
        f"pushes[0].peak_N={peak_N}", "pushes[0].hold_s=0.1", "pushes[0].fall_s=0.0", "stop.criterion=held",
        "servo.force_feedforward=last_link", *method, *extra])  # fmt: skip


@pytest.fixture(scope="module")
def static_N():
    scenario = load_scenario(BASE)
    arm = load_arm(**scenario.arm.model_arguments())
    return capacity.static_limit_N(arm, np.asarray(scenario.arm.q0_rad), [-1.0, 0.0, 0.0], scenario.pushes[0].point_m)


def _stop(run):
    return run.summary()["stats"]["stopped_early"]


@pytest.mark.parametrize("method", [STILL, PSEUDOINVERSE], ids=["holding_still", "pseudoinverse"])
def test_a_continued_run_is_the_run_from_the_start(static_N, method):
    rate = static_N * RATE_OF_STATIC
    runs = ContinuedRuns(_scenario(1.25 * static_N, rate, method=method))
    first, from_s = runs.run(_scenario(1.25 * static_N, rate, method=method))
    assert from_s == 0.0 and _stop(first)["criterion"] == "saturation", _stop(first)
    for factor in (0.97, 0.995, 1.003):  # held below the limit; just above it, a failure in the hold
        scenario = _scenario(factor * static_N, rate, method=method)
        continued, from_s = runs.run(scenario)
        fresh = simulate(scenario)
        # it continued from a context saved just before its push stopped rising (one push history until then)
        assert scenario.pushes[0].start_s + scenario.pushes[0].rise_s - 0.06 < from_s, from_s
        assert from_s <= scenario.pushes[0].start_s + scenario.pushes[0].rise_s
        np.testing.assert_array_equal(continued.t_s, fresh.t_s)
        np.testing.assert_allclose(continued.q_rad, fresh.q_rad, rtol=0, atol=1e-12)
        np.testing.assert_allclose(continued.tau_Nm, fresh.tau_Nm, rtol=0, atol=1e-9)
        np.testing.assert_allclose(continued.push_W_N, fresh.push_W_N, rtol=1e-12, atol=1e-12)
        np.testing.assert_array_equal(continued.anchor_times_s, fresh.anchor_times_s)
        a, b = _stop(continued), _stop(fresh)
        assert (a is None) == (b is None), (a, b)
        if a is not None:
            assert (a["criterion"], a["at_s"], a["began_s"]) == (b["criterion"], b["at_s"], b["began_s"])
        assert continued.stats["steps"] == fresh.stats["steps"]


def test_a_scenario_that_differs_in_more_than_its_push_runs_from_the_start(static_N):
    rate = static_N * RATE_OF_STATIC
    runs = ContinuedRuns(_scenario(1.25 * static_N, rate))
    runs.run(_scenario(1.25 * static_N, rate))
    other = _scenario(0.9 * static_N, rate, "servo.bandwidth_rad_per_s=30.0")
    assert not runs.continuable(other)
    run, from_s = runs.run(other)
    assert from_s == 0.0 and _stop(run) is None
    # a push of another rate is the same run only until it starts
    slower = _scenario(0.9 * static_N, 0.5 * rate)
    assert runs.continuable(slower)
    _, from_s = runs.run(slower)
    assert from_s <= slower.pushes[0].start_s


def test_two_pushes_agree_until_the_shorter_rise_ends_at_one_rate():
    a = Profile(start_s=0.1, rise_s=0.6, peak_N=60.0, hold_s=0.1, fall_s=0.0)
    assert agreement_s(a, a) == math.inf
    assert agreement_s(a, a._replace(rise_s=0.3, peak_N=30.0)) == pytest.approx(0.4)
    assert agreement_s(a, a._replace(peak_N=61.0)) == 0.1  # another rate: until the push starts
    assert agreement_s(a, a._replace(start_s=0.2)) == 0.1
    assert agreement_s(a, a._replace(hold_s=0.5)) == pytest.approx(0.7)  # the same rise, held longer
