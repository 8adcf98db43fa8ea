"""Accuracy beside speed (section 6 of `python -m benchmarks`), and what every accuracy
comparison of the benchmarks uses: the reference integrator and the deviations of one run from
another.

* `REFERENCE_INTEGRATOR`: RK5 at accuracy 1e-10, max step 1 ms, the runs' truth;
* `deviations(run, reference)`: the max differences of one run from another over their log samples
  (joint angles, orientation error, tool position, sensor torque and force);
* `bench_accuracy`: the frontal push under the scenario's integrator, explicit Euler and RK3
  (fixed 1 ms) against `REFERENCE_INTEGRATOR`.
"""

from __future__ import annotations

import copy

import numpy as np
from pydrake.systems.analysis import SimulatorConfig

from kernel_drake.experiments import paper
from kernel_drake.sim.builder import build_diagram, run_built
from kernel_drake.sim.scenario import load_scenario

REFERENCE_INTEGRATOR = SimulatorConfig(integration_scheme="runge_kutta5", max_step_size=0.001, accuracy=1e-10)
INTEGRATORS = {
    "default (scenario)": None,
    "explicit_euler, fixed 1 ms": SimulatorConfig(
        integration_scheme="explicit_euler", max_step_size=0.001, use_error_control=False
    ),
    "runge_kutta3, fixed 1 ms": SimulatorConfig(
        integration_scheme="runge_kutta3", max_step_size=0.001, use_error_control=False
    ),
}


def integrator_text(config) -> str:
    if config.use_error_control:
        return f"{config.integration_scheme}, max step {config.max_step_size:g} s, accuracy {config.accuracy:g}"
    return f"{config.integration_scheme}, fixed step {config.max_step_size:g} s"


def run_with_integrator(scenario, config):
    """A run of `scenario` with the integrator `config` (None: the scenario's own)."""
    s = copy.deepcopy(scenario)
    if config is not None:
        s.simulator = config
    return run_built(s, *build_diagram(s))


def deviations(run, reference) -> dict:
    """Max differences of one run from the reference run, over the common log samples."""
    if not np.array_equal(run.t_s, reference.t_s):
        raise ValueError("the runs were logged at different times")

    def max_abs(a, b) -> float:
        return float(np.abs(a - b).max())

    return {
        "max_abs_dq_rad": max_abs(run.q_rad, reference.q_rad),
        "max_abs_d_orientation_error_rad": max_abs(
            run.orientation_error_rad["measured"], reference.orientation_error_rad["measured"]
        ),
        "max_abs_d_position_m": max_abs(run.tool_position_m["measured"], reference.tool_position_m["measured"]),
        "max_abs_d_sensor_torque_Nm": max_abs(run.wrench_sensor[:, :3], reference.wrench_sensor[:, :3]),
        "max_abs_d_sensor_force_N": max_abs(run.wrench_sensor[:, 3:], reference.wrench_sensor[:, 3:]),
    }


def _run_costs(run) -> dict:
    return {
        "wall_s": run.stats["simulation_wall_time_s"],
        "steps": run.stats["steps"],
        "derivative_evaluations": run.stats["derivative_evaluations"],
    }


def bench_accuracy(log) -> dict:
    scenario = load_scenario(paper.scenario_path("paper_frontal_push"))
    reference = run_with_integrator(scenario, REFERENCE_INTEGRATOR)
    rows = [{"integrator": "runge_kutta5, accuracy 1e-10, max step 1 ms (reference)", **_run_costs(reference)}]
    for config in INTEGRATORS.values():
        run = run_with_integrator(scenario, config)
        text = integrator_text(scenario.simulator if config is None else config)
        rows.append(
            {
                "integrator": text + (" (ours, default)" if config is None else ""),
                **_run_costs(run),
                **deviations(run, reference),
            }
        )
        log(f"  {rows[-1]['integrator']}: max |Δq| {rows[-1]['max_abs_dq_rad']:.2e} rad, {rows[-1]['wall_s']:.3f} s")
    return {
        "scenario": "paper_frontal_push",
        "duration_s": scenario.duration_s,
        "compared_at": f"every log sample ({scenario.log_period_s:g} s)",
        "rows": rows,
    }
