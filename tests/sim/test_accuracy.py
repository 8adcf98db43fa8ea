"""The default integrator is accurate: a push scenario under the scenario's default integrator
matches an RK5 run at accuracy 1e-10 (numbers, not timing).

Tolerances are ~10× or more above what was measured (frontal push, first 1 s; Drake 1.51.1,
default = runge_kutta2 at a fixed 1 ms step):

| quantity | measured max |Δ| (frontal) | (left, below pushes) | tolerance |
|---|---|---|---|
| joint angles q | 2.1e-7 rad | 5.4e-7, 6.1e-7 | 5e-6 rad |
| measured orientation error | 2.2e-7 rad | 8.1e-7, 3.4e-7 | 5e-6 rad |
| tool position | 4.9e-8 m | 1.5e-7, 1.9e-7 | 1e-6 m |
| sensor force | 1.2e-5 N | 1.7e-5, 1.9e-5 | 2e-4 N |
| sensor torque | 4.4e-7 N·m | 8.1e-7, 8.0e-7 | 1e-5 N·m |

The reference itself is converged: RK5 at 1e-10 and at 1e-12 (0.5 ms) differ by < 1e-12 rad. The
bounds still tell integrators apart: explicit Euler at the same 1 ms step errs by ~1e-4 rad in q.
`python -m benchmarks` prints the same comparison over the full 3 s.
"""

import numpy as np
import pytest
from pydrake.systems.analysis import SimulatorConfig

from kernel_drake.experiments.paper import scenario_path
from kernel_drake.sim.builder import simulate
from kernel_drake.sim.scenario import load_scenario

REFERENCE = SimulatorConfig(integration_scheme="runge_kutta5", max_step_size=0.001, accuracy=1e-10)
TOLERANCES = {
    "q_rad": 5e-6,
    "orientation_error_rad": 5e-6,
    "position_m": 1e-6,
    "sensor_force_N": 2e-4,
    "sensor_torque_Nm": 1e-5,
}


def frontal_push_1s(simulator_config=None):
    scenario = load_scenario(scenario_path("paper_frontal_push"))
    scenario.duration_s = 1.0  # the push starts at 0.5 s and reaches its 10 N peak at 0.8 s
    if simulator_config is not None:
        scenario.simulator = simulator_config
    return simulate(scenario)


def max_differences(run, reference):
    assert np.array_equal(run.t_s, reference.t_s), "both runs log at the same instants"
    return {
        "q_rad": np.abs(run.q_rad - reference.q_rad).max(),
        "orientation_error_rad": np.abs(
            run.orientation_error_rad["measured"] - reference.orientation_error_rad["measured"]
        ).max(),
        "position_m": np.abs(run.tool_position_m["measured"] - reference.tool_position_m["measured"]).max(),
        "sensor_force_N": np.abs(run.wrench_sensor[:, 3:] - reference.wrench_sensor[:, 3:]).max(),
        "sensor_torque_Nm": np.abs(run.wrench_sensor[:, :3] - reference.wrench_sensor[:, :3]).max(),
    }


@pytest.fixture(scope="module")
def reference():
    return frontal_push_1s(REFERENCE)


@pytest.fixture(scope="module")
def default_run():
    return frontal_push_1s()


def test_the_comparison_covers_a_real_push_and_real_motion(reference):
    # The signals compared are far above the tolerances: the push acts, the arm moves along the kernel.
    assert np.linalg.norm(reference.push_W_N, axis=1).max() == pytest.approx(10.0)
    assert np.linalg.norm(reference.wrench_sensor[:, 3:], axis=1).max() > 5.0, "N: the sensor reads the push"
    assert np.abs(reference.q_rad - reference.q_rad[0]).max() > 0.2, "rad: the kernel motion"
    assert reference.orientation_error_rad["measured"].max() > 1e-3, "rad: the push turns the tool"


def test_default_integrator_matches_rk5_at_1e_10(default_run, reference):
    differences = max_differences(default_run, reference)
    for name, tolerance in TOLERANCES.items():
        assert differences[name] <= tolerance, f"{name}: max |Δ| {differences[name]:.3g} > {tolerance:g}"
    assert np.isfinite(default_run.q_rad).all()


def test_the_reference_is_converged(reference):
    tighter = frontal_push_1s(SimulatorConfig(integration_scheme="runge_kutta5", max_step_size=0.0005, accuracy=1e-12))
    differences = max_differences(tighter, reference)
    # Ten times below every tolerance above: the reference's own error does not use up the margin.
    for name, tolerance in TOLERANCES.items():
        assert differences[name] <= 0.1 * tolerance, f"{name}: the reference moved by {differences[name]:.3g}"


def test_the_tolerances_tell_a_first_order_integrator_apart(reference):
    euler = frontal_push_1s(
        SimulatorConfig(integration_scheme="explicit_euler", max_step_size=0.001, use_error_control=False)
    )
    differences = max_differences(euler, reference)
    assert differences["q_rad"] > TOLERANCES["q_rad"], f"explicit Euler: max |Δq| {differences['q_rad']:.3g}"
