"""One simulation to count the instructions of under callgrind: a measure that a busy machine does not move.

Wall and CPU times on cores shared with other work vary by tens of percent from run to run; the
instructions a simulation executes do not. Run one variant of one paper scenario under callgrind,
collecting only inside `Simulator::AdvanceTo` (the build, Initialize and the imports are left out):

    valgrind --tool=callgrind --callgrind-out-file=cg.ours.out --collect-atstart=no \\
        "--toggle-collect=drake::systems::Simulator<double>::AdvanceTo*" \\
        python -m benchmarks.count_run paper_three_kernels ours 0.2

then `callgrind_annotate --inclusive=yes cg.ours.out` gives every C++ function's instructions (the
systems' Calc and event handlers, the plant's dynamics, the integrator, the Python callbacks).
Variants: ``ours`` (the design's diagram), ``watched`` (the same with the run's `Watchdog` as the
simulator's monitor, as `kernel_drake.sim.builder.run_built` sets it: its checks at every step), ``separate`` (the servo with its own model terms: the
feedforward not written by the sensor) and ``floor`` (`benchmarks.reference` with the minimal
Python sensor, tracking the x_desired of a run's logs, `--logs` a `logs.npz` of the scenario:
its own simulation is not counted then).
"""

import argparse
import functools

from benchmarks.reference import build_reference, desired_trajectory, make_reference_simulator
from kernel_drake.experiments import paper
from kernel_drake.robot.arm import quiet_continuous_joint_limits
from kernel_drake.sim.builder import Parts, build_diagram, make_simulator
from kernel_drake.sim.results import Run
from kernel_drake.sim.scenario import load_scenario
from kernel_drake.systems.servo import ServoWithCorrections
from kernel_drake.systems.watchdog import Watchdog

VARIANTS = ("ours", "watched", "separate", "floor")


def simulator_of(name: str, variant: str, logs: str | None = None):
    """An initialized simulator of `variant` of the paper scenario `name`."""
    scenario = load_scenario(paper.scenario_path(name))
    if variant == "floor":
        reference = build_reference(scenario, desired_trajectory(Run.load(logs)), push=True, sensor="minimal")
        simulator = make_reference_simulator(scenario, reference)
    else:
        parts = Parts(servo=functools.partial(ServoWithCorrections)) if variant == "separate" else Parts()
        diagram, handles = build_diagram(scenario, parts=parts)
        simulator = make_simulator(scenario, diagram, handles)
        if variant == "watched":
            watchdog = Watchdog(diagram, handles, scenario.stop)
            simulator.set_monitor(watchdog)
            watchdog.start()
    simulator.Initialize()
    return simulator


def main(argv=None) -> int:
    """Build, initialize, then advance one variant for `duration_s` (the part callgrind counts)."""
    parser = argparse.ArgumentParser(prog="python -m benchmarks.count_run", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    parser.add_argument("scenario", choices=paper.EXPERIMENTS)
    parser.add_argument("variant", choices=VARIANTS)
    parser.add_argument("duration_s", type=float)
    parser.add_argument("--logs", help="a logs.npz of the scenario (floor: its x_desired is tracked)")
    args = parser.parse_args(argv)
    if args.variant == "floor" and args.logs is None:
        parser.error("floor: give --logs, a logs.npz of the scenario (its x_desired is tracked)")
    with quiet_continuous_joint_limits():
        simulator_of(args.scenario, args.variant, args.logs).AdvanceTo(args.duration_s)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
