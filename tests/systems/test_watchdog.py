"""The watchdog's per-step checks 1-3 (blow-up, joint ranges, velocity limits) as one comparison of
the whole continuous state against per-entry bounds: the same verdicts as the checks themselves,
at the bounds and one double beyond them."""

import numpy as np
import pytest
from pydrake.systems.framework import EventStatus

from kernel_drake.experiments import paper
from kernel_drake.sim.builder import build_diagram, make_simulator
from kernel_drake.sim.scenario import load_scenario
from kernel_drake.systems.stop_config import BLOW_UP_LIMIT
from kernel_drake.systems.watchdog import Watchdog, _state_offset


@pytest.fixture(scope="module")
def built():
    scenario = load_scenario(paper.scenario_path("paper_three_kernels"))
    diagram, handles = build_diagram(scenario)
    simulator = make_simulator(scenario, diagram, handles)
    return scenario, diagram, handles, simulator.get_mutable_context()


def _verdict(built, entry: int, value: float):
    """The watchdog's criterion (None: the step passes) with continuous-state entry `entry` = `value`."""
    scenario, diagram, handles, context = built
    x0 = context.get_continuous_state_vector().CopyToVector()
    x = x0.copy()
    x[entry] = value
    context.SetContinuousState(x)
    watchdog = Watchdog(diagram, handles, scenario.stop)
    watchdog.start()
    status = watchdog(context)
    context.SetContinuousState(x0)
    passed = status.severity() == EventStatus.Severity.kSucceeded
    assert passed == (not watchdog.stop)
    return None if passed else watchdog.stop["criterion"]


def test_the_joint_ranges_and_velocity_limits_hold_at_their_bounds_and_stop_beyond(built):
    _, diagram, handles, _ = built
    arm, q = handles.arm, _state_offset(diagram, handles.plant)
    for j in (0, 3, arm.n - 1):
        upper, lower, v_max = arm.q_upper_rad[j], arm.q_lower_rad[j], arm.v_limit_rad_per_s[j]
        assert _verdict(built, q + j, upper) is None and _verdict(built, q + j, lower) is None
        assert _verdict(built, q + j, np.nextafter(upper, np.inf)) == "joint_range"
        assert _verdict(built, q + j, np.nextafter(lower, -np.inf)) == "joint_range"
        assert _verdict(built, q + arm.n + j, -v_max) is None
        assert _verdict(built, q + arm.n + j, np.nextafter(v_max, np.inf)) == "velocity_limit"


def test_a_state_entry_at_the_blow_up_limit_or_not_finite_stops_the_run(built):
    _, diagram, handles, context = built
    q = _state_offset(diagram, handles.plant)
    others = [i for i in range(context.num_continuous_states()) if not q <= i < q + 2 * handles.arm.n]
    assert others, "the diagram has continuous states beside the plant's (z)"
    for entry in (others[0], others[-1]):
        assert _verdict(built, entry, np.nextafter(BLOW_UP_LIMIT, 0.0)) is None
        assert _verdict(built, entry, -np.nextafter(BLOW_UP_LIMIT, 0.0)) is None
        for value in (BLOW_UP_LIMIT, -BLOW_UP_LIMIT, np.nan, np.inf):
            assert _verdict(built, entry, value) == "blew_up"
    assert _verdict(built, q, np.nan) == "blew_up"


def test_the_state_the_watchdog_reads_at_each_step_is_the_simulators():
    """The watchdog reads the continuous state through views of its leaves' vectors, bound once:
    at every step of a short run they give the whole state exactly as a copy through Drake does."""
    scenario = load_scenario(paper.scenario_path("paper_frontal_push"))
    diagram, handles = build_diagram(scenario)
    simulator = make_simulator(scenario, diagram, handles)
    watchdog = Watchdog(diagram, handles, scenario.stop)
    steps = []

    def monitor(root_context):
        copied = root_context.get_continuous_state_vector().CopyToVector()
        steps.append(np.array_equal(watchdog._state(root_context), copied) and watchdog._root is root_context)
        return watchdog(root_context)

    simulator.set_monitor(monitor)
    watchdog.start()
    simulator.AdvanceTo(0.05)
    assert len(steps) > 40 and all(steps), "the views follow the state the integrator writes in place"
    assert not watchdog.stop
