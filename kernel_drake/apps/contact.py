"""Contact tasks on Drake's contact physics (docs/contact.md): every contact scenario
(diagrams/contact_*.yaml: press, press while pushed, layers, breakthrough, slide; those on a
third-party arm whose model package is not installed are skipped with a line saying so) simulated on the
study engine (Dask: a LocalCluster of --workers processes, default one per core, or the running
scheduler at --scheduler tcp://HOST:PORT; the study's progress display while they run), each reduced to one row of figures (`kernel_drake.experiments.contact`).

Writes into --out (default out/contact/): contact.md (the table and the goals), contact.json
(`rows`: scenario, method, hardware, ss_error_pct, overshoot_pct, settling_s, contact_losses,
tangential_mm, orientation_mrad, min_torque_margin, lunge_mm, sensor_vs_contact_pct, and
force_rms_pct (over a slide), force_max_error_pct (after the first phase, on a layered block), wall_s, stopped_early) and contact_<scenario>.png (the normal force against the
desired, the tangential and orientation deviation, the smallest torque margin); with --record,
<scenario>.html: a live recording (a second simulation with Meshcat) showing the contact bodies,
the tip and the contact forces (Drake's ContactVisualizer). The last line names the output folder
and what it holds.
"""

import sys
from pathlib import Path

from kernel_drake.apps.cli import (
    ArgumentParser,
    add_cluster_arguments,
    add_json_argument,
    add_scenario_set_arguments,
    check_cluster_arguments,
    json_result,
    run_guarded,
)
from kernel_drake.apps.launch import lazy
from kernel_drake.data import DIAGRAMS_DIR, scenario_file
from kernel_drake.outputs import OutputDirectory, write_json, wrote_line
from kernel_drake.sim.scenario import load_scenario

tasks = lazy("kernel_drake.experiments.contact")
methods = lazy("kernel_drake.experiments.contact_methods")
scenario_set = lazy("kernel_drake.studies.scenario_set")
figures = lazy("kernel_drake.viz.contact")
packages = lazy("kernel_drake.robot.model_packages")

# The contact tasks' goals (docs/contact.md): (scenario, figure, limit); a figure above its limit is "NOT met".
GOALS = (
    ("contact_press", "ss_error_pct", 1.0), ("contact_press", "overshoot_pct", 10.0),
    ("contact_press", "settling_s", 0.3), ("contact_press", "contact_losses", 0),
    ("contact_press", "tangential_mm", 0.2), ("contact_press", "orientation_mrad", 2.0),
    ("contact_press", "sensor_vs_contact_pct", 1.0), ("contact_press", "sensor_vs_contact_lowpass_pct", 1.0),
    ("contact_press_pushed", "tangential_mm", 0.2), ("contact_press_pushed", "orientation_mrad", 2.0),
    ("contact_press_pushed", "ss_error_pct", 1.0),
    ("contact_layers", "force_max_error_pct", 5.0), ("contact_breakthrough", "lunge_mm", 2.0),
    ("contact_slide", "force_rms_pct", 5.0), ("contact_slide", "tangential_mm", 0.5),
    ("contact_press_panda", "ss_error_pct", 1.0), ("contact_press_panda", "overshoot_pct", 10.0),
    ("contact_press_panda", "settling_s", 0.3), ("contact_press_panda", "contact_losses", 0),
    ("contact_slide_panda", "force_rms_pct", 5.0), ("contact_slide_panda", "tangential_mm", 0.5),
)  # fmt: skip


def columns() -> tuple[str, ...]:
    """The table's columns: the scenario, its method and hardware, every figure (`METRICS`), the wall time."""
    return ("scenario", "method", "hardware", *tasks.METRICS, "wall_s")


REALISTIC_LIMITS = {"ss_error_pct": 3.0}  # what the realistic hardware is allowed beyond the ideal goals


def scenario_files() -> list[Path]:
    """The shipped contact scenarios, diagrams/contact_*.yaml."""
    return sorted(DIAGRAMS_DIR.glob("contact_*.yaml"))


def missing_model(scenario) -> str | None:
    """Why the scenario's arm model is not installed (a `package://` model whose package is missing,
    the Panda's example-robot-data without the `arms` extra), None if it is there or a plain file."""
    uri = packages.package_uri(scenario.arm.model) if scenario.arm.model else None
    if uri is None:
        return None
    try:
        packages.package_folder(uri[len(packages.SCHEME) :].split("/", 1)[0])
    except packages.ArmModelError as error:
        return str(error)
    return None


def _installed(loaded, *, shipped: bool, log) -> list:
    """The (path, scenario) pairs whose arm model is installed. Of the shipped set, one line per skipped
    scenario; a named scenario without its model is bad input (ArmModelError naming the file)."""
    kept = []
    for path, scenario in loaded:
        reason = missing_model(scenario)
        if reason is None:
            kept.append((path, scenario))
        elif shipped:
            log(f"skipped {path.name}: {reason}")
        else:
            raise packages.ArmModelError(f"{path}: arm.model: {reason}")
    return kept


def _cell(value) -> str:
    if value is None:
        return "–"
    return f"{value:.4g}" if isinstance(value, float) else str(value)


def _table(rows) -> str:
    lines = ["# Contact tasks (kernel_drake.apps.contact)", "",
             "Normal force: the plant's ContactResults at the tool. ss_error: the worst hold's last 0.2 s; "
             "overshoot, settling (2 % band): after each ramp; tangential: the tool point from its commanded "
             "path; lunge: past the point where the plate gave way; force_rms: over the slide; force_max_error: from "
             "the first phase's end (across a layered block's stiffness change).", "",
             "| " + " | ".join(columns()) + " |", "|" + "---|" * len(columns())]  # fmt: skip
    lines += ["| " + " | ".join(_cell(row[c]) for c in columns()) + " |" for row in rows]
    lines += ["", "## Goals", ""]
    for scenario, key, ideal_limit in GOALS:
        for row in (r for r in rows if r["scenario"].removesuffix(f"_{r['hardware']}") == scenario):
            limit = ideal_limit if row["hardware"] == "ideal" else REALISTIC_LIMITS.get(key, ideal_limit)
            value = row[key]
            verdict = "met" if value is not None and value <= limit else "NOT met"
            lines.append(f"* {row['scenario']} ({row['hardware']}): {key} = {_cell(value)} ≤ {limit:g}: {verdict}")
    lines += methods.comparison_lines(rows)
    stopped = [f"* {r['scenario']}: {r['stopped_early']}" for r in rows if r["stopped_early"]]
    return "\n".join(lines + (["", "## Stopped early", "", *stopped] if stopped else [])) + "\n"


def run(*, out_dir="out/contact", paths=None, overrides=(), record=False, workers=None, scheduler=None,
        log=print) -> dict:  # fmt: skip
    """Simulate the contact scenarios (on the study engine: a LocalCluster of `workers`, or the
    scheduler at `scheduler`) and write the outputs, the lines to `log`; returns contact.json's content."""
    files = [scenario_file(p) for p in (paths or scenario_files())]
    loaded = [(path, load_scenario(path, overrides=list(overrides))) for path in files]
    loaded = _installed(loaded, shipped=paths is None, log=log)
    scenarios = [scenario for _, scenario in loaded]
    points = scenario_set.run_scenarios(loaded, tasks.CONTACT, overrides=list(overrides), workers=workers,
                                        scheduler=scheduler, label="contact", log=log)  # fmt: skip
    results = [{**p["record"]["summary"]["row"], "profile": p["arrays"]["profile"]} for p in points]
    rows = [{key: value for key, value in r.items() if key != "profile"} for r in results]
    summary = {"rows": rows}
    text = _table(rows)
    with OutputDirectory(out_dir) as staging:
        write_json(staging / "contact.json", summary)
        (staging / "contact.md").write_text(text)
        for r in results:
            suffix = "" if r["hardware"] == "ideal" else f"_{r['hardware']}"
            figures.plot_contact(r["profile"], staging / f"{r['scenario']}{suffix}.png",
                         title=f"{r['scenario']}: {r['method']} ({r['hardware']} hardware)")  # fmt: skip
        for scenario in scenarios if record else ():
            tasks.record_contact(scenario, staging / f"{scenario.name}.html")
        written = [f.name for f in staging.iterdir()]
    log(text)
    log(wrote_line(out_dir, written))
    return summary


def main(argv=None, prog: str = "contact") -> int:
    """The `kernel-drake contact` command: parse `argv`, run, return the exit code."""
    parser = add_scenario_set_arguments(
        ArgumentParser(prog=prog, description=__doc__), kind="contact", out="out/contact"
    )
    parser.add_argument("--record", action="store_true",
                        help="also write <scenario>.html, a live 3-D recording with the contact forces")  # fmt: skip
    add_json_argument(parser, what="contact.json's content; the progress and the table go to stderr")
    add_cluster_arguments(parser)
    args = parser.parse_args(argv)
    check_cluster_arguments(parser, args)

    def body() -> int:
        json_result(args.json, lambda: run(out_dir=args.out, paths=args.scenarios, overrides=args.set,
                                           record=args.record, workers=args.workers, scheduler=args.scheduler))  # fmt: skip
        return 0

    return run_guarded(prog, body)


if __name__ == "__main__":
    sys.exit(main())
