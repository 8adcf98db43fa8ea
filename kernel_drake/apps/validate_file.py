"""Check a scenario or a study file without running it: the file, every field, and what only the
arm's model can check (the model file, the start configuration against its limits and
singularities, the independent joints, the sensor weld) — the scenario's diagram is built, not
simulated; a study's base scenario and every point are resolved. Prints one line: what the file
is and that it is valid, or why not (exit 2)."""

import sys

from kernel_drake.apps.cli import ArgumentParser, run_guarded
from kernel_drake.apps.launch import lazy
from kernel_drake.config import parse_yaml, read_text
from kernel_drake.data import scenario_file
from kernel_drake.experiments.study_evaluations import STUDY_EVALUATIONS
from kernel_drake.sim.scenario import load_scenario
from kernel_drake.studies import spec

builder = lazy("kernel_drake.sim.builder")
points_ = lazy("kernel_drake.studies.points")


def _is_study(path) -> bool:
    """A study file names its axes; a scenario never does."""
    tree = parse_yaml(read_text(path), source=str(path))
    return isinstance(tree, dict) and "axes" in tree


def validate(name_or_path) -> str:
    """One line saying what the file at `name_or_path` is; raises the input's error if it is not valid."""
    try:
        path = scenario_file(name_or_path)
    except ValueError:
        path = spec.study_file(name_or_path)
    if _is_study(path):
        study = spec.load_study(path, STUDY_EVALUATIONS)
        points = points_.expand(study, STUDY_EVALUATIONS)
        invalid = sum(point.task is None for point in points)
        return f"{path}: a valid study of {len(points)} points ({invalid} of them invalid scenarios) on {study.base}"
    scenario = load_scenario(path)
    _, handles = builder.build_diagram(scenario)
    return (f"{path}: a valid scenario ({handles.arm.n} joints, {scenario.duration_s:g} s, "
            f"{len(scenario.pushes)} push(es))")  # fmt: skip


def main(argv=None, prog: str = "validate_file") -> int:
    """The `kernel-drake validate` command: parse `argv`, check the file, return the exit code."""
    parser = ArgumentParser(prog=prog, description=__doc__)
    parser.add_argument("file", help="a scenario or study YAML file, or the name of a shipped one")
    args = parser.parse_args(argv)

    def body() -> int:
        print(validate(args.file))
        return 0

    return run_guarded(prog, body)


if __name__ == "__main__":
    sys.exit(main())
