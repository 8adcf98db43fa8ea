"""The cost of realistic hardware: an ideal and a `hardware: {profile: realistic}` run side by side.

For each paper push experiment, the ideal and the realistic diagram are built once and simulated
`reps` times each after a warm-up, alternately (`benchmarks.profiling.timed_side_by_side`, so
the machine's load falls on both alike); the ratio of the median simulation times is the cost
of the imperfections (goal: at most `MAX_RATIO`). Both the wall time and this process's CPU time
are kept: on a loaded machine the CPU time's ratio is the steadier one.
"""

from benchmarks.profiling import timed_side_by_side
from kernel_drake.experiments.hardware_prediction import PUSH_EXPERIMENTS
from kernel_drake.experiments.paper import scenario_path
from kernel_drake.outputs import markdown_table
from kernel_drake.robot.arm import quiet_continuous_joint_limits
from kernel_drake.sim.builder import build_diagram, make_simulator
from kernel_drake.sim.scenario import load_scenario

MAX_RATIO = 1.5


def bench_hardware(*, reps: int = 3, seed: int = 0, log=print) -> dict:
    """{experiment: ideal and realistic median wall s, their ratio}, and the worst ratio against MAX_RATIO."""
    rows = {}
    for name in PUSH_EXPERIMENTS:
        path = scenario_path(name)
        ideal = load_scenario(path)
        real = load_scenario(path, overrides=["hardware.profile=realistic", f"hardware.seed={seed}"])
        makes = {}
        for label, scenario in (("ideal", ideal), ("realistic", real)):
            diagram, handles = build_diagram(scenario)
            makes[label] = lambda s=scenario, d=diagram, h=handles: make_simulator(s, d, h)
        with quiet_continuous_joint_limits():
            t = timed_side_by_side(makes, ideal.duration_s, reps)
        rows[name] = {"ideal_wall_s": t["ideal"]["wall_s_median"], "realistic_wall_s": t["realistic"]["wall_s_median"],
                      "ideal_cpu_s": t["ideal"]["cpu_s_median"], "realistic_cpu_s": t["realistic"]["cpu_s_median"],
                      "wall_ratio": t["realistic"]["wall_s_median"] / t["ideal"]["wall_s_median"],
                      "ratio": t["realistic"]["cpu_s_median"] / t["ideal"]["cpu_s_median"]}  # fmt: skip
        r = rows[name]
        log(f"  {name}: CPU ideal {r['ideal_cpu_s']:.3f} s, realistic {r['realistic_cpu_s']:.3f} s, "
            f"{r['ratio']:.2f}× (wall {r['wall_ratio']:.2f}×)")  # fmt: skip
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
        "## 10. Realistic hardware against ideal (`benchmarks.hardware`)\n\n"
        f"`hardware: {{profile: realistic, seed: 0}}` against the ideal arm, built once, simulated "
        f"{result['reps']} times each, alternately (medians):\n\n"
        + markdown_table(header, rows)
        + f"\n\nWorst CPU ratio {result['worst_ratio']:.2f}× against the goal ≤ {result['goal_ratio']:g}×: {verdict}."
    )
