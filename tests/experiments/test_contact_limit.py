"""The press's limit along the contact normal (`kernel_drake.experiments.contact_limit`): what a
trial counts as held, on the paper arm's press (diagrams/contact_press.yaml; static limit along the
normal at the start 92 N)."""

import numpy as np

from kernel_drake.experiments.contact_limit import PressTrialSettings, longest_saturation_start, press_trial
from tests.helpers import DIAGRAMS

PRESS = DIAGRAMS / "contact_press.yaml"
SHORT = PressTrialSettings(ramp_s=0.4, hold_s=0.3)


def test_a_saturation_counts_once_it_outlasts_the_allowance():
    t = np.arange(10) * 0.005
    saturated = np.zeros((10, 2))
    saturated[2:4, 0] = 1  # 5 ms: within the 10 ms allowance
    assert longest_saturation_start(t, saturated) is None
    saturated[5:9, 1] = 1  # 15 ms
    assert longest_saturation_start(t, saturated) == 5


def test_a_press_below_the_limit_holds_and_one_far_above_fails_by_saturation():
    held = press_trial(PRESS, 40.0, SHORT)
    assert held["held"], held
    assert abs(held["final_N"] - 40.0) <= 0.05 * 40.0, held
    failed = press_trial(PRESS, 400.0, SHORT)
    assert not failed["held"] and failed["criterion"] == "saturation", failed
    assert 40.0 < failed["failure_N"] < 400.0, failed
