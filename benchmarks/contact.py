"""The cost of contact: a 5 s contact scenario against a 5 s paper push scenario, side by side.

The contact press (diagrams/contact_press.yaml: Drake's discrete plant, SAP, point contact at 1 ms,
the force task's loop at the kernel anchors) and its impedance-controlled twin
(contact_press_impedance.yaml: the Cartesian torque law in Python at the servo period), both run
for 5 s (the last force held), against the paper's frontal push (paper_frontal_push.yaml, the
continuous plant) run for 5 s. Each diagram is built once and simulated `reps` times after a
warm-up, alternately (`benchmarks.profiling.timed_side_by_side`); goal: each contact scenario at
most `MAX_RATIO` × the push scenario's median CPU time (the wall time's ratio beside it).

    python -c "from benchmarks.contact import bench_contact; print(bench_contact())"
"""

from pathlib import Path

from benchmarks.profiling import timed_side_by_side
from kernel_drake.outputs import markdown_table
from kernel_drake.robot.arm import quiet_continuous_joint_limits
from kernel_drake.sim.builder import build_diagram, make_simulator
from kernel_drake.sim.scenario import load_scenario

DIAGRAMS = Path(__file__).resolve().parent.parent / "diagrams"
DURATION_S = 5.0
MAX_RATIO = 3.0
PUSH = "paper_frontal_push"
CONTACT = ("contact_press", "contact_press_impedance")


def bench_contact(*, reps: int = 3, log=print) -> dict:
    """{scenario: median wall and CPU s}, each contact scenario's ratio to the push's, against MAX_RATIO."""
    makes = {}
    for name in (PUSH, *CONTACT):
        scenario = load_scenario(DIAGRAMS / f"{name}.yaml", overrides=[f"duration_s={DURATION_S}"])
        diagram, handles = build_diagram(scenario)
        makes[name] = lambda s=scenario, d=diagram, h=handles: make_simulator(s, d, h)
    with quiet_continuous_joint_limits():
        t = timed_side_by_side(makes, DURATION_S, reps)
    rows = {name: {"wall_s": t[name]["wall_s_median"], "cpu_s": t[name]["cpu_s_median"]} for name in makes}
    for name in CONTACT:
        rows[name]["ratio"] = rows[name]["cpu_s"] / rows[PUSH]["cpu_s"]
        rows[name]["wall_ratio"] = rows[name]["wall_s"] / rows[PUSH]["wall_s"]
        log(f"  {name}: CPU {rows[name]['cpu_s']:.3f} s against {rows[PUSH]['cpu_s']:.3f} s, "
            f"{rows[name]['ratio']:.2f}× (wall {rows[name]['wall_ratio']:.2f}×)")  # fmt: skip
    worst = max(rows[name]["ratio"] for name in CONTACT)
    return {"reps": reps, "duration_s": DURATION_S, "scenarios": rows, "worst_ratio": worst,
            "goal_ratio": MAX_RATIO, "holds": worst <= MAX_RATIO}  # fmt: skip


def markdown_section(result: dict | None) -> str:
    """The contact section of benchmark.md: the table of `bench_contact`'s result ("" without one)."""
    if not result:
        return ""
    header = ("scenario (5 s)", "CPU (s)", "wall (s)", "CPU ratio to the push", "wall ratio")
    rows = [(name, f"{r['cpu_s']:.3f}", f"{r['wall_s']:.3f}", f"{r['ratio']:.2f}×" if "ratio" in r else "1",
             f"{r['wall_ratio']:.2f}×" if "wall_ratio" in r else "1") for name, r in result["scenarios"].items()]  # fmt: skip
    verdict = "met" if result["holds"] else "NOT met"
    return (
        "## 11. Contact against a paper push (`benchmarks.contact`)\n\n"
        f"{result['duration_s']:g} s of each, built once, simulated {result['reps']} times each, alternately (medians):\n\n"
        + markdown_table(header, rows)
        + f"\n\nWorst CPU ratio {result['worst_ratio']:.2f}× against the goal ≤ {result['goal_ratio']:g}×: {verdict}."
    )
