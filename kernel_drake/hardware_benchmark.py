"""The cost of realistic hardware: an ideal and a `hardware: {profile: realistic}` run side by side.

For each paper push experiment, the ideal and the realistic diagram are built once and simulated
`reps` times each, alternately (so the machine's load falls on both alike); the ratio of the
median simulation times is the cost of the imperfections (goal: at most `MAX_RATIO`). Both the
wall time and this process's CPU time are kept: on a loaded machine the CPU time's ratio is the
steadier one.
"""

import statistics
import time

from kernel_drake.arm import quiet_continuous_joint_limits
from kernel_drake.diagram import build_diagram, make_simulator
from kernel_drake.hardware_prediction import PUSH_EXPERIMENTS
from kernel_drake.paper import scenario_path
from kernel_drake.report import markdown_table
from kernel_drake.scenario import load_scenario

MAX_RATIO = 1.5


def _simulate_s(scenario, diagram, handles) -> tuple[float, float]:
    """(wall s, CPU s) of one run of a built diagram."""
    simulator = make_simulator(scenario, diagram, handles)
    wall, cpu = time.perf_counter(), time.process_time()
    with quiet_continuous_joint_limits():
        simulator.AdvanceTo(scenario.duration_s)
    return time.perf_counter() - wall, time.process_time() - cpu


def bench_hardware(*, reps: int = 3, seed: int = 0, log=print) -> dict:
    """{experiment: ideal and realistic median wall s, their ratio}, and the worst ratio against MAX_RATIO."""
    rows = {}
    for name in PUSH_EXPERIMENTS:
        path = scenario_path(name)
        ideal = load_scenario(path)
        real = load_scenario(path, overrides=["hardware.profile=realistic", f"hardware.seed={seed}"])
        built = {label: (s, *build_diagram(s, source=name)) for label, s in (("ideal", ideal), ("realistic", real))}
        walls = {label: [] for label in built}
        for _ in range(reps):
            for label, args in built.items():
                walls[label].append(_simulate_s(*args))
        med = {label: [statistics.median(x) for x in zip(*w)] for label, w in walls.items()}
        rows[name] = {"ideal_wall_s": med["ideal"][0], "realistic_wall_s": med["realistic"][0],
                      "ideal_cpu_s": med["ideal"][1], "realistic_cpu_s": med["realistic"][1],
                      "wall_ratio": med["realistic"][0] / med["ideal"][0],
                      "ratio": med["realistic"][1] / med["ideal"][1]}  # fmt: skip
        log(f"  {name}: CPU ideal {med['ideal'][1]:.3f} s, realistic {med['realistic'][1]:.3f} s, "
            f"{rows[name]['ratio']:.2f}× (wall {rows[name]['wall_ratio']:.2f}×)")  # fmt: skip
    worst = max(r["ratio"] for r in rows.values())
    return {
        "reps": reps,
        "experiments": rows,
        "worst_ratio": worst,
        "goal_ratio": MAX_RATIO,
        "holds": worst <= MAX_RATIO,
    }


def markdown_section(result: dict | None) -> str:
    """Section 10 of benchmark.md: the table of `bench_hardware`'s result ("" without one)."""
    if not result:
        return ""
    header = ("experiment", "ideal CPU (s)", "realistic CPU (s)", "CPU ratio", "wall ratio")
    rows = [(name, f"{r['ideal_cpu_s']:.3f}", f"{r['realistic_cpu_s']:.3f}", f"{r['ratio']:.2f}×",
             f"{r['wall_ratio']:.2f}×") for name, r in result["experiments"].items()]  # fmt: skip
    verdict = "met" if result["holds"] else "NOT met"
    return (
        "## 10. Realistic hardware against ideal (`kernel_drake.hardware_benchmark`)\n\n"
        f"`hardware: {{profile: realistic, seed: 0}}` against the ideal arm, built once, simulated "
        f"{result['reps']} times each, alternately (medians):\n\n"
        + markdown_table(header, rows)
        + f"\n\nWorst CPU ratio {result['worst_ratio']:.2f}× against the goal ≤ {result['goal_ratio']:g}×: {verdict}."
    )
