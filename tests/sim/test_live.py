"""The live run (`kernel-drake live`) driven headless, as a hand on the page would drive it: a
slider set from Python (`Meshcat.SetSliderValue`), the simulator stepped (as fast as it goes: no
real-time rate, no wall clock), the deviation read back. The paper's frontal push scenario."""

import numpy as np
import pytest

from kernel_drake.apps import live as live_app
from kernel_drake.sim.live import (
    ORIENTATION_READOUT,
    POSITION_READOUT,
    SWITCH,
    LiveRunStopped,
    build_live,
    max_push_N,
)
from kernel_drake.sim.scenario import ScenarioError, load_scenario
from kernel_drake.systems.live_push import AZIMUTH, ELEVATION, MAGNITUDE, push_unit_W
from kernel_drake.viz.recording import quiet_meshcat

from helpers import DIAGRAMS

PAPER = DIAGRAMS / "paper_frontal_push.yaml"


@pytest.fixture(scope="module")
def meshcat():
    return quiet_meshcat()


def push_W(live) -> np.ndarray:
    return live.push.force_W(live.push.GetMyContextFromRoot(live.simulator.get_context()))


def advance(live, duration_s: float):
    """Advance by `duration_s` in frames; the largest orientation deviation (mrad) met and the last deviation."""
    largest, deviation = 0.0, None
    for _ in range(round(duration_s / 0.05)):
        deviation = live.advance(0.05)
        largest = max(largest, deviation.orientation_mrad)
    return largest, deviation


def test_push_directions_follow_the_named_pushes():
    """Azimuth 0 is frontal (−x), 90 from the left (−y), elevation 90 from below (+z)."""
    np.testing.assert_allclose(push_unit_W(0, 0), [-1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(push_unit_W(90, 0), [0, -1, 0], atol=1e-12)
    np.testing.assert_allclose(push_unit_W(30, 90), [0, 0, 1], atol=1e-12)


def test_a_slider_push_deflects_the_tool_and_the_servo_takes_it_back(meshcat):
    """No push: a few hundredths of a mrad; the magnitude slider at 10 N frontal: the deviation
    grows (the paper arm's 10 N push: about 0.45 mrad) and the read-outs in the page show it; the
    slider back at 0: the servo brings the tool back. The azimuth turns the force."""
    live = build_live(load_scenario(PAPER), meshcat, realtime_rate=0.0)
    assert max_push_N(live.scenario) == 20.0
    quiet, _ = advance(live, 0.3)
    meshcat.SetSliderValue(MAGNITUDE, 10.0)
    pushed, deviation = advance(live, 0.5)
    np.testing.assert_allclose(push_W(live), [-10.0, 0.0, 0.0], atol=1e-9)
    assert pushed > 0.3 and pushed > 3 * quiet, f"10 N: {pushed:.3f} mrad, no push: {quiet:.3f} mrad"
    assert meshcat.GetSliderValue(ORIENTATION_READOUT) == pytest.approx(deviation.orientation_mrad, abs=1e-3)
    assert meshcat.GetSliderValue(POSITION_READOUT) == pytest.approx(deviation.position_mm, abs=1e-3)
    meshcat.SetSliderValue(AZIMUTH, 90.0)
    live.advance(0.05)
    np.testing.assert_allclose(push_W(live), [0.0, -10.0, 0.0], atol=1e-9)
    meshcat.SetSliderValue(MAGNITUDE, 0.0)
    _, released = advance(live, 0.5)
    assert released.orientation_mrad < 0.5 * pushed, f"released: {released.orientation_mrad:.3f} mrad"
    root = live.simulator.get_context()  # no history kept: the logs are emptied every frame
    assert all(logger.FindLog(root).num_samples() == 0 for logger in live.handles.loggers.values())
    meshcat.SetSliderValue(AZIMUTH, 0.0)


def test_the_switch_stops_and_restarts_the_kernel_motion(meshcat):
    """Switched off, the desired joints hold still (rates zero, q_d constant) while the arm holds
    its pose; switched on, the self-motion moves again at the law's rates (q7 at 0.259 rad/s)."""
    for name in (MAGNITUDE, ELEVATION):
        meshcat.SetSliderValue(name, 0.0)
    live = build_live(load_scenario(PAPER), meshcat, realtime_rate=0.0)
    advance(live, 0.2)
    moving = live.self_motion_rates()
    assert abs(moving[6]) == pytest.approx(0.25876, rel=1e-6) and live.law_on

    def q_d():
        source = live.handles.source
        return source.desired(source.GetMyContextFromRoot(live.simulator.get_context()))[0]

    meshcat.SetSliderValue(SWITCH, 0.0)
    live.advance(0.05)
    held_at, (largest, _) = q_d(), advance(live, 0.3)
    assert not live.law_on and not live.self_motion_rates().any()
    np.testing.assert_array_equal(q_d(), held_at)
    assert largest < 0.3, f"holding still: {largest:.3f} mrad"
    meshcat.SetSliderValue(SWITCH, 1.0)
    live.advance(0.1)
    assert live.law_on and abs(live.self_motion_rates()[6]) == pytest.approx(0.25876, rel=1e-6)
    assert np.abs(q_d() - held_at).max() > 0.02  # q7 moved on, 0.1 s at 0.259 rad/s


def test_the_command_prints_the_page_and_a_status_line(meshcat, capsys):
    """`kernel-drake live SCENARIO --duration S`: the page's address, status lines, exit 0."""
    lines = []
    live_app.run(scenario_path=PAPER, duration_s=0.2, realtime_rate=1000.0, meshcat=meshcat, report=lines.append)
    assert lines[0].startswith("live: paper_frontal_push at http://") and meshcat.web_url() in lines[0]
    assert lines[-1].startswith("t    0.20 s") and "kernel law on" in lines[-1], lines


def test_a_scenario_without_a_kernel_law_is_one_line():
    """The pseudo-inverse baseline has no switch: one line naming the file and the field."""
    with pytest.raises(ScenarioError, match=r"paper_frontal_push.yaml: kernel.method: live switches a kernel law"):
        live_app.run(scenario_path=PAPER, overrides=["kernel.method=pseudoinverse", "kernel.period_s=0"],
                     meshcat=object())  # fmt: skip


def test_the_scenarios_stop_rules_end_a_live_run_with_a_reason(meshcat):
    """A push beyond the scenario's tolerance (here stop.max_deviation_rad = 0.2 mrad, a 10 N push:
    about 0.43 mrad) ends the run: `LiveRunStopped` saying when and why."""
    meshcat.SetSliderValue(MAGNITUDE, 0.0)
    live = build_live(load_scenario(PAPER, overrides=["stop.max_deviation_rad=0.0002"]), meshcat, realtime_rate=0.0)
    advance(live, 0.1)
    meshcat.SetSliderValue(MAGNITUDE, 10.0)
    with pytest.raises(LiveRunStopped, match=r"at t = 0\.1\d* s .*deviat"):
        advance(live, 0.5)
    meshcat.SetSliderValue(MAGNITUDE, 0.0)
