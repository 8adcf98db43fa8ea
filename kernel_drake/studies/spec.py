"""A study: one base scenario, axes of field values, one point per combination (`kernel_drake.studies.runner`
runs them on Dask, `kernel_drake.studies.store` keeps them, `kernel_drake.studies.plots` draws them).

A study file (YAML; unknown keys are errors, as in a scenario)::

    name: frontal_push_magnitude          # the output folder: out/studies/<name>/
    base: ../paper_frontal_push.yaml      # a file relative to this one, else a shipped name (.yaml optional)
    mode: grid                            # grid (product of the axes) | zip (side by side) | random
    samples: 0                            # random: how many points (seeded by `seed`)
    set: [stop.max_orientation_error_rad=0.2]   # PATH=VALUE overrides of every point
    axes:
      - field: pushes[0].peak_N           # a field path into the scenario, checked against its schema
        values: [5.0, 10.0, 20.0]         # or range / logrange: {start, stop, num}, directions: {count},
      - field: kernel.anchor              #    postures: {kind: paper_style | regular, count, seed}
        values: [planned, projected]
    metrics: [measured.orientation_error_rad.max]   # summary paths to tabulate (default: the evaluation's headline metrics)
    evaluate: simulate                    # simulate (Run.summary()) | planned_errors | contact
    logs: false                           # also keep each point's logs (points/<key>.npz)

`base` is found by `kernel_drake.data.scenario_file`: a file at that path relative to the study
file first, then the shipped scenario of that bare name, with or without `.yaml`; a base found
nowhere is a `StudyError` naming the places tried.

`load_study(path)` returns a validated `Study` or raises `StudyError` (one line: file, field,
reason); the field paths of the axes and of `set` are checked against the Scenario schema here,
their values point by point when the points are resolved (`kernel_drake.studies.points`: axes ->
points, keys, `run_point`), so an invalid point is a row, not an error of the study. `evaluate`
says what a point computes: `simulate` (the run's `Run.summary()`), `planned_errors` (the
kinematic predictions of `kernel_drake.experiments.starts`, for the start-posture sensitivity) or
`contact` (a contact task's row: `kernel_drake.experiments.study_evaluations`). In YAML's
flow style a field path needs quotes: ``{field: "pushes[0].peak_N", values: [5.0]}``.
"""

import dataclasses
import re
import typing
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from kernel_drake.config import ConfigError, attached, check_choice, check_number, load_typed, parse_yaml, read_text
from kernel_drake.data import DIAGRAMS_DIR, exists, not_found, scenario_file
from kernel_drake.sim.overrides import parse_path, schema_problem
from kernel_drake.sim.scenario import Scenario, ScenarioError, load_scenario
from kernel_drake.studies.evaluations import EVALUATIONS, Evaluation, path_problem

MODES = ("grid", "zip", "random")
STATUSES = ("ok", "invalid", "blew_up", "stopped", "error")
POSTURE_KINDS = ("paper_style", "regular")
MAX_POINTS = 100_000
MAX_AXIS_VALUES = 10_000
KEY_CHARS = 20  # hex digits of the sha256 kept as a point's key
STUDIES_DIR = DIAGRAMS_DIR / "studies"


class StudyError(ConfigError):
    """A study file that cannot be run; the message is ``<file>: <field>: <reason>``."""


def study_error(name: str, reason: str) -> StudyError:
    """A `StudyError` saying `<field>: <reason>` (the loader attaches the file)."""
    return StudyError(f"{name}: {reason}")


@dataclass
class Span:
    """`num` values from `start` to `stop`, both included: evenly spaced (range) or in ratio (logrange)."""

    start: float = 0.0
    stop: float = 1.0
    num: int = 2


@dataclass
class Directions:
    """`count` unit vectors spread evenly over the sphere (a Fibonacci lattice); random mode: uniform."""

    count: int = 12


@dataclass
class Postures:
    """`count` seeded start postures (rad) of the base scenario's arm: `paper_style` ones
    (`kernel_drake.kinematics.postures.is_paper_style`, the paper arm) or `regular` ones (uniform in the joint
    limits, away from singular configurations)."""

    kind: str = "paper_style"
    count: int = 10
    seed: int = 0


SPANS = {"range": Span, "logrange": Span, "directions": Directions, "postures": Postures}


@dataclass
class Axis:
    """One axis: a scenario field path and where its values come from (exactly one of them)."""

    field: str = ""
    values: typing.Any = None  # a list of YAML values, kept as written
    range: Span | None = None
    logrange: Span | None = None
    directions: Directions | None = None
    postures: Postures | None = None


@dataclass
class Study:
    """A study file (module docstring); `path` and `base_path` are filled in by `load_study`."""

    name: str = ""
    description: str = ""
    base: str = ""
    evaluate: str = "simulate"
    mode: str = "grid"
    samples: int = 0
    seed: int = 0
    set: list[str] = dataclasses.field(default_factory=list)
    axes: list[Axis] = dataclasses.field(default_factory=list)
    metrics: list[str] = dataclasses.field(default_factory=list)
    logs: bool = False  # also keep each point's logs (points/<key>.npz)
    path: str = ""
    base_path: str = ""

    def metric_paths(self) -> list[str]:
        """The summary paths of the results table (`load_study` fills in the evaluation's headline
        metrics when the file names none)."""
        return list(self.metrics)


def check_field_path(path: str, *, where: str) -> None:
    """`path` names a field of the Scenario schema (``pushes[0].peak_N``, ``arm.q0_rad[6]``)."""
    try:
        steps = parse_path(path)
    except ScenarioError:
        raise study_error(where, f"{path[:60]!r} is not a field path (e.g. pushes[0].peak_N)") from None
    problem = schema_problem(steps, Scenario)
    if problem is None:
        return
    done, step = problem.done, problem.step
    if isinstance(step, int):
        raise study_error(where, f"{done or path} is not a list; [{step}] cannot index it")
    if problem.fields is None:
        raise study_error(where, f"{done} has no field {step!r}")
    raise study_error(where, f"{path}: unknown field {step!r}; fields of {done or 'a scenario'}: "
                     f"{', '.join(problem.fields)}")  # fmt: skip


def _load_axis(node, where: str) -> Axis:
    if not isinstance(node, dict):
        raise study_error(where, "expected a mapping with field and values (or range, logrange, ...)")
    plain = {key: value for key, value in node.items() if key not in ("values", *SPANS)}
    axis = load_typed(Axis, plain, where=where, error=StudyError)
    axis.values = node.get("values")
    for name, schema in SPANS.items():
        if name in node:
            setattr(axis, name, load_typed(schema, node[name], where=f"{where}.{name}", error=StudyError))  # fmt: skip
    return axis


def _validate_axis(axis: Axis, where: str) -> None:
    check_field_path(axis.field, where=f"{where}.field")
    given = [name for name in ("values", *SPANS) if getattr(axis, name) is not None]
    if len(given) != 1:
        raise study_error(where, f"give exactly one of values, {', '.join(SPANS)} (got {', '.join(given) or 'none'})")
    if axis.values is not None and (not isinstance(axis.values, list) or not 0 < len(axis.values) <= MAX_AXIS_VALUES):
        raise study_error(f"{where}.values", f"expected a list of 1 to {MAX_AXIS_VALUES:,} values")
    span = axis.range or axis.logrange
    if span is not None:
        name = f"{where}.{given[0]}"
        check_number(f"{name}.start", span.start, positive=axis.logrange is not None, error=StudyError)
        check_number(f"{name}.stop", span.stop, positive=axis.logrange is not None, error=StudyError)
    counted = span.num if span else getattr(axis.directions or axis.postures, "count", None)
    if counted is not None and not 1 <= counted <= MAX_AXIS_VALUES:
        raise study_error(f"{where}.{given[0]}", f"between 1 and {MAX_AXIS_VALUES:,} values, got {counted}")
    if axis.postures is not None:
        check_choice(f"{where}.postures.kind", axis.postures.kind, POSTURE_KINDS, error=StudyError)
        seed = axis.postures.seed
        if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**32:
            raise study_error(f"{where}.postures.seed", f"must be a whole number in [0, 2^32), got {seed!r}")


def validate(study: Study, evaluations: Mapping[str, Evaluation] = EVALUATIONS) -> None:
    """Every field of the study file, and the base scenario (the values of `set` and the axes are
    checked point by point: `set: [pushes[0].direction=vector]` needs the axis of the vector)."""
    if not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,99}", study.name):
        raise study_error("name", f"{study.name[:60]!r}: 1-100 letters, digits, '_', '.', '-' (a folder name)")
    check_choice("evaluate", study.evaluate, tuple(evaluations), error=StudyError)
    check_choice("mode", study.mode, MODES, error=StudyError)
    if study.logs and not evaluations[study.evaluate].has_logs:
        raise study_error("logs", f"only a simulation has logs (evaluate: {study.evaluate})")
    if study.mode == "random" and not 1 <= study.samples <= MAX_POINTS:
        raise study_error("samples", f"random mode draws 1 to {MAX_POINTS:,} samples, got {study.samples}")
    if study.mode != "random" and study.samples:
        raise study_error("samples", "only random mode draws samples (grid and zip take the axes' values)")
    if not 0 <= study.seed < 2**32:
        raise study_error("seed", f"must be in [0, 2^32), got {study.seed}")
    if not study.axes:
        raise study_error("axes", "a study needs at least one axis")
    for i, axis in enumerate(study.axes):
        _validate_axis(axis, f"axes[{i}]")
    fields = [axis.field for axis in study.axes]
    if len(set(fields)) != len(fields):
        raise study_error("axes", f"a field is on two axes: {fields}")
    for i, metric in enumerate(study.metrics):
        try:
            steps = parse_path(metric)
        except ScenarioError:
            raise study_error(f"metrics[{i}]", f"{metric[:60]!r} is not a summary path") from None
        problem = path_problem(evaluations[study.evaluate], steps, metric)
        if problem:
            raise study_error(f"metrics[{i}]", problem)
    for i, override in enumerate(study.set):
        path, equals, _ = override.partition("=")
        if not equals:
            raise study_error(f"set[{i}]", f"{override[:60]!r}: expected PATH=VALUE")
        check_field_path(path.strip(), where=f"set[{i}]")
    load_scenario(study.base_path)


def study_file(name_or_path) -> Path:
    """A study file: the path if it exists, else the shipped study of that name (diagrams/studies/); a
    bare name that is neither is a StudyError naming both places and the closest shipped studies."""
    path = Path(name_or_path)
    if exists(path) or path.suffix or len(path.parts) != 1:
        return path
    shipped = STUDIES_DIR / f"{path.name}.yaml"
    if shipped.is_file():
        return shipped
    names = sorted(p.stem for p in STUDIES_DIR.glob("*.yaml"))
    raise not_found([path, shipped], names, source=str(name_or_path)[:200], error=StudyError, kind="studies")


def _base_path(base: str, directory) -> Path:
    """The base scenario: `kernel_drake.data.scenario_file` relative to the study's folder (a
    file there, else a shipped scenario's name, with or without `.yaml`)."""
    if not base:
        raise study_error("base", "name the base scenario file (relative to the study file)")
    try:
        path = scenario_file(base, directory=directory)
    except ScenarioError as failure:
        raise study_error("base", str(failure)[:400]) from None
    if not path.is_file():
        raise study_error("base", f"{path}: not a regular file")
    return path.resolve()


def loads_study(text: str, *, source: str, directory, evaluations: Mapping[str, Evaluation] = EVALUATIONS) -> Study:
    """Parse and validate study YAML `text` (`source` names it in errors; `base` is relative to
    `directory`; `evaluate` one of `evaluations`)."""
    tree = parse_yaml(text, source=source, error=StudyError)
    with attached(source):
        study = _study(tree, directory)
        study.path = source
        validate(study, evaluations)
    study.metrics = study.metrics or list(evaluations[study.evaluate].headline_metrics)
    return study


def _study(tree, directory) -> Study:
    """The Study of a YAML tree, its axes loaded one by one (an error names its axis)."""
    if not isinstance(tree, dict):
        raise study_error("<root>", "expected a mapping of study fields (name, base, axes, ...)")
    axes = tree.get("axes", [])
    if not isinstance(axes, list):
        raise study_error("axes", "expected a list of axes")
    top = {key: value for key, value in tree.items() if key != "axes"}
    for key in ("path", "base_path"):  # filled in here, never written
        if key in top:
            raise study_error(key, "unknown field (the loader sets it)")
    study = load_typed(Study, top, where="", error=StudyError)
    study.axes = [_load_axis(node, f"axes[{i}]") for i, node in enumerate(axes)]
    study.base_path = str(_base_path(study.base, directory))
    return study


def load_study(path, evaluations: Mapping[str, Evaluation] = EVALUATIONS) -> Study:
    """Read and validate a study file (a path, or a shipped study's name); raises StudyError."""
    path = study_file(path)
    text = read_text(path, error=StudyError)
    return loads_study(text, source=str(path), directory=Path(path).parent, evaluations=evaluations)
