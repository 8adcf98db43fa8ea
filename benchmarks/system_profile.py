"""The per-system profile of one scenario: what each system of the diagram costs in one run.

* our Python systems: an exclusive wall-clock timer around every entry point Drake calls
  (`benchmarks.profiling.ENTRY_POINTS`: outputs, events, derivatives); a row includes the C++ work
  the entry point triggers (the reaction forces the sensor reads: a forward and inverse dynamics
  pass, which the floor's minimal sensor pays as well);
* inside the sensor's row, what its sample does beyond the floor's minimal sensor (the tare, the
  Jacobian, the feedforward): our diagram with the sample reduced to the minimal one's, timed
  interleaved with the rest (`sensor_beyond_minimal_s`, not a row: the timer row includes it);
* what one leaf system more costs in Drake's bookkeeping: our diagram with EXTRA_LEAVES
  ConstantVectorSources more (`per_leaf_s`, beside the diagram's `leaves`);
* the C++ systems, by removing or replacing one at a time, each variant timed interleaved with
  the full diagram (medians): the loggers (all but the state's removed), the C++ x_desired (a
  constant instead) and the servo (a constant torque instead: its C++ systems are the difference
  less its Python part's timers);
* the plant and the integrator: the plant alone under the scenario's integrator (a constant
  actuation; the integrator is fixed-step, so the same steps and derivative evaluations);
* Drake's bookkeeping (events, caches, ports of the other systems): what is left of the
  instrumented run's wall time, by difference.

The rows sum to the instrumented run's wall time; `whole_s` is the uninstrumented run's (the
benchmark's "ours": the simulation and the monitors' pose errors from the logs after it), and
`sum_over_whole` says how close the two are (the timers' own cost). `python -m benchmarks
--profile-only` writes it (`benchmarks.report.system_profile_markdown`).
"""

from __future__ import annotations

import os

import numpy as np
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput, PassThrough

from benchmarks.profiling import after_run, timed_call, timed_side_by_side, timers_on_entry_points
from kernel_drake.robot.arm import add_arm
from kernel_drake.sim import builder as sim_builder
from kernel_drake.sim.builder import DEFAULT_PARTS, Parts, build_diagram, make_simulator
from kernel_drake.sim.scenario import Scenario
from kernel_drake.systems.force_sensor import ForceSensorModel


class ConstantTorqueServo(Diagram):
    """A stand-in for `ServoWithCorrections` with its ports (`x_measured`, `x_desired`, `a_desired`,
    `wrench_sensor` in; `tau`, `saturated`, `z` out) and none of its work: the torque is the model's
    gravity compensation at the start configuration, held; the inputs feed nothing."""

    def __init__(self, arm, gains, *, period_s: float, **_):
        super().__init__()
        n = arm.n
        self.n, self.period_s = n, period_s
        builder = DiagramBuilder()
        for name, size in (("x_measured", 2 * n), ("x_desired", 2 * n), ("a_desired", n), ("wrench_sensor", 6)):
            builder.ExportInput(builder.AddNamedSystem(f"unused.{name}", PassThrough(size)).get_input_port(), name)
        tau = -arm.plant.CalcGravityGeneralizedForces(arm.context)
        for name, value in (("tau", tau), ("saturated", np.zeros(n)), ("z", np.zeros(2 * n))):
            builder.ExportOutput(builder.AddNamedSystem(name, ConstantVectorSource(value)).get_output_port(), name)
        builder.BuildInto(self)

    def python_parts(self) -> list:
        """None: the stand-in has no Python part."""
        return []

    def latch(self, context) -> None:
        """Nothing to latch: the torque is constant."""


def _built_replacing(scenario: Scenario, step: str, stand_in):
    """Our diagram of `scenario`, built with the builder's step `step` (a function or class of
    `kernel_drake.sim.builder`) replaced by `stand_in` for this build only."""
    original = getattr(sim_builder, step)
    setattr(sim_builder, step, stand_in)
    try:
        return build_diagram(scenario)
    finally:
        setattr(sim_builder, step, original)


def _without_loggers(scenario: Scenario):
    """Our diagram with only the state's logger (the other loggers removed)."""

    def state_logger_only(*, builder, arm, period_s, **_):
        logger = LogVectorOutput(arm.plant.get_state_output_port(), builder, publish_period=period_s)
        return {"x": logger}

    return _built_replacing(scenario, "_add_loggers", state_logger_only)


def _with_constant_x_desired(scenario: Scenario):
    """Our diagram with x_desired a constant (the start's) instead of the C++ system on the anchor."""

    def constant(*, builder, source_system):
        q_d, v_d = source_system.desired(source_system.CreateDefaultContext())
        return builder.AddNamedSystem("x_desired", ConstantVectorSource(np.concatenate([q_d, v_d]))).get_output_port()

    return _built_replacing(scenario, "_add_x_desired", constant)


class MinimalSampleSensor(ForceSensorModel):
    """ForceSensorModel with its ports and events whose sample does only what the floor's minimal
    sensor does (`benchmarks.reference.MinimalSensor`): the plant's reaction forces, one joint's
    wrench copied into the reading; no tare, no Jacobian, `tau_feedforward` stays zero."""

    def _sample(self, context, discrete_state):
        wrench = self._reaction_port.Eval(context)[self._joint_index].get_coeffs()
        discrete_state.get_mutable_value(self._state)[:] = wrench


def _with_minimal_sample(scenario: Scenario):
    """Our diagram with the sensor's sample reduced to the minimal sensor's (`MinimalSampleSensor`)."""
    return _built_replacing(scenario, "ForceSensorModel", MinimalSampleSensor)


EXTRA_LEAVES = 10  # ConstantVectorSources added to measure what one more leaf system costs


def _with_extra_leaves(scenario: Scenario):
    """Our diagram with EXTRA_LEAVES ConstantVectorSources more, connected to nothing: what Drake's
    bookkeeping of a leaf system costs (each is asked for its events and notified of every time and
    state change)."""
    original = sim_builder._add_monitors

    def with_leaves(*, builder, **kwargs):
        for i in range(EXTRA_LEAVES):
            builder.AddNamedSystem(f"extra_leaf.{i}", ConstantVectorSource(np.zeros(1)))
        return original(builder=builder, **kwargs)

    return _built_replacing(scenario, "_add_monitors", with_leaves)


def _plant_alone(scenario: Scenario):
    """A simulator maker of the plant alone, actuated by the gravity compensation at the start, with
    the scenario's integrator."""
    builder = DiagramBuilder()
    arm = add_arm(builder=builder, plant_config=scenario.plant.drake(), **scenario.arm.model_arguments())
    q0 = np.asarray(scenario.arm.q0_rad, float)
    arm.plant.SetPositions(arm.context, q0)
    tau = builder.AddSystem(ConstantVectorSource(-arm.plant.CalcGravityGeneralizedForces(arm.context)))
    builder.Connect(tau.get_output_port(), arm.plant.get_actuation_input_port())
    diagram = builder.Build()

    def make():
        simulator = Simulator(diagram)
        ApplySimulatorConfig(scenario.simulator.drake(), simulator)
        arm.plant.SetPositions(arm.plant.GetMyMutableContextFromRoot(simulator.get_mutable_context()), q0)
        return simulator

    return make


def _difference(timings: dict, full: str, variant: str) -> float:
    """Median wall time of `full` less that of `variant` (s): what the removed part costs."""
    return timings[full]["wall_s_median"] - timings[variant]["wall_s_median"]


AFTER_LABEL = "after the run: the monitors' pose errors from the logs"


def _instrumented(scenario: Scenario, totals: dict):
    """(a simulator maker, the after-run work) of our diagram built with a timer around every
    Python entry point (the classes are patched while it is built: its systems keep the timed
    methods, diagrams built afterwards do not), adding [ns, calls] to totals["system.method"]."""
    with timers_on_entry_points(totals):
        diagram, handles = build_diagram(scenario)
    return _maker(scenario, (diagram, handles)), timed_call(after_run(handles), AFTER_LABEL, totals)


def _python_rows(totals: dict, runs: int, duration_s: float) -> list[dict]:
    """The timed entry points as profile rows, per run (the mean over `runs` runs)."""
    return [
        {"part": label, "how": "timer", "calls_per_sim_s": calls / runs / duration_s,
         "us_per_call": ns / calls * 1e-3, "s_per_run": ns * 1e-9 / runs}
        for label, (ns, calls) in sorted(totals.items(), key=lambda kv: -kv[1][0])
    ]  # fmt: skip


def _removed_rows(timings: dict, servo_python_s: float) -> list[dict]:
    """The C++ parts measured by removal or replacement (differences of interleaved medians)."""
    servo = _difference(timings, "full", "constant_servo") - servo_python_s
    rows = [
        ("loggers (all but the state's, removed)", _difference(timings, "full", "state_logger_only")),
        ("x_desired (C++ SymbolicVectorSystem, replaced by a constant)", _difference(timings, "full", "constant_x_desired")),
        ("servo's C++ systems (the servo replaced by a constant torque, less its Python rows)", servo),
        ("plant and integrator (the plant alone, same integrator and steps)", timings["plant_alone"]["wall_s_median"]),
    ]  # fmt: skip
    return [{"part": part, "how": "removal", "s_per_run": s} for part, s in rows]


def system_profile(scenario: Scenario, *, reps: int = 3) -> dict:
    """The per-system profile of `scenario` (the module docstring): {"rows", "whole_s",
    "instrumented_s", "measured_s", "rest_s", "sum_over_whole", "load_average"}; every variant's
    runs interleaved (one warm-up each, then `reps` rounds)."""
    T = scenario.duration_s
    diagram, handles = build_diagram(scenario)
    totals = {}
    instrumented, instrumented_after = _instrumented(scenario, totals)
    servo_parts = Parts(servo=ConstantTorqueServo, push_source=DEFAULT_PARTS.push_source)
    makes = {
        "ours": _maker(scenario, (diagram, handles)),
        "instrumented": instrumented,
        "full": _maker(scenario, (diagram, handles)),
        "state_logger_only": _maker(scenario, _without_loggers(scenario)),
        "constant_x_desired": _maker(scenario, _with_constant_x_desired(scenario)),
        "minimal_sample": _maker(scenario, _with_minimal_sample(scenario)),
        "extra_leaves": _maker(scenario, _with_extra_leaves(scenario)),
        "constant_servo": _maker(scenario, build_diagram(scenario, parts=servo_parts)),
        "plant_alone": _plant_alone(scenario),
    }
    afters = {"ours": after_run(handles), "instrumented": instrumented_after}
    timings = timed_side_by_side(makes, T, reps, afters)
    python = _python_rows(totals, reps + 1, T)  # the warm-up and the timed runs
    servo_python_s = sum(r["s_per_run"] for r in python if r["part"].startswith("servo."))
    rows = python + _removed_rows(timings, servo_python_s)
    measured = sum(r["s_per_run"] for r in rows)
    instrumented_s = timings["instrumented"]["wall_s_median"]
    rest = instrumented_s - measured
    rows.append({"part": "Drake's bookkeeping: events, caches, the other C++ systems (by difference)",
                 "how": "difference", "s_per_run": rest})  # fmt: skip
    whole = timings["ours"]["wall_s_median"]
    return {
        "scenario": scenario.name,
        "duration_s": T,
        "reps": reps,
        "rows": rows,
        "whole_s": whole,
        "instrumented_s": instrumented_s,
        "measured_s": measured,
        "rest_s": rest,
        "sum_over_whole": instrumented_s / whole,
        "measured_over_whole": measured / whole,
        # Inside the sensor's timer row: what its sample does beyond the floor's minimal sensor.
        "sensor_beyond_minimal_s": _difference(timings, "full", "minimal_sample"),
        "with_minimal_sample_s": timings["minimal_sample"]["wall_s_median"],
        "per_leaf_s": -_difference(timings, "full", "extra_leaves") / EXTRA_LEAVES,
        "leaves": _leaf_count(diagram),
        "load_average": os.getloadavg(),
    }


def _leaf_count(system) -> int:
    """The number of leaf systems of a diagram."""
    if not isinstance(system, Diagram):
        return 1
    return sum(_leaf_count(s) for s in system.GetSystems())


def _maker(scenario: Scenario, built):
    """A simulator maker of a built (diagram, handles)."""
    diagram, handles = built
    return lambda: make_simulator(scenario, diagram, handles)
