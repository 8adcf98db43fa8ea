"""The methods side by side (docs/contact.md): the rows of `kernel-drake contact` grouped by task
(the scenario without its method suffix), one table per task that more than one method ran, and
per figure which method did best and where the paper's kernel method beats or loses to the
conventional ones (`task.method` impedance, parallel; `kernel_drake.systems.contact_control`).
"""

# a scenario's method suffix (diagrams/contact_<task>[_<method>][_<hardware>].yaml)
METHOD_SUFFIXES = ("_impedance", "_parallel", "_force_aware")
# the figures compared: (key, what, True where higher is better)
FIGURES = (
    ("ss_error_pct", "steady-state force error (%)", False),
    ("overshoot_pct", "overshoot (%)", False),
    ("settling_s", "settling (s)", False),
    ("tangential_mm", "tangential tip deviation (mm)", False),
    ("orientation_mrad", "orientation deviation (mrad)", False),
    ("min_torque_margin", "smallest torque margin", True),
    ("lunge_mm", "lunge past the breakthrough (mm)", False),
)
KERNEL = "kernel/linear/explicit"


def task_of(row) -> str:
    """The task a row ran: its scenario less the method suffix, with its hardware ("contact_press (ideal)")."""
    name = row["scenario"].removesuffix(f"_{row['hardware']}")
    for suffix in METHOD_SUFFIXES:
        name = name.removesuffix(suffix)
    return f"{name} ({row['hardware']})"


def _cell(value) -> str:
    return "–" if value is None else f"{value:.3g}"


def _verdicts(rows) -> list[str]:
    """Per figure: the kernel method's value against each conventional method's, beats/loses."""
    kernel = next((r for r in rows if r["method"] == KERNEL), None)
    others = [r for r in rows if r["method"] in ("impedance", "parallel")]
    lines = []
    for key, what, higher_better in FIGURES if kernel else ():
        if kernel[key] is None:
            continue
        for other in (o for o in others if o[key] is not None):
            mine, theirs = kernel[key], other[key]
            better = mine > theirs if higher_better else mine < theirs
            verdict = "ties" if mine == theirs else ("beats" if better else "loses to")
            lines.append(f"* {what}: kernel {_cell(mine)} {verdict} {other['method']} {_cell(theirs)}")
    return lines


def comparison_lines(rows) -> list[str]:
    """contact.md's section "Methods side by side" (module docstring); [] when no task ran more than one method."""
    tasks: dict[str, list] = {}
    for row in rows:
        tasks.setdefault(task_of(row), []).append(row)
    compared = {task: group for task, group in tasks.items() if len({r["method"] for r in group}) > 1}
    if not compared:
        return []
    lines = ["", "## Methods side by side", ""]
    header = ["method", *(key for key, _, _ in FIGURES)]
    for task, group in compared.items():
        lines += [f"### {task}", "", "| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
        lines += ["| " + " | ".join([r["method"], *(_cell(r[key]) for key, _, _ in FIGURES)]) + " |" for r in group]
        lines += ["", *_verdicts(group), ""]
    return lines
