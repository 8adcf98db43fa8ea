"""Overrides of a scenario's fields without editing its file: ``--set pushes[0].peak_N=20``.

Each override is ``PATH=VALUE``: PATH a dotted field path into the scenario, with ``[i]`` for a
list item (``kernel.anchor``, ``pushes[0].peak_N``, ``arm.q0_rad[6]``); VALUE YAML (``20``,
``projected``, ``[0.1, 0, 0]``, ``{direction: left}``). They are applied to the file's YAML tree
before it is typed and validated, so an override is checked exactly like the file (an unknown
field names the closest valid one) — the way Drake's hardware_sim takes `--scenario_text`. An
index one past a list's end appends an item (``pushes[0].peak_N=20`` on a file without pushes
adds a default push with that peak).

Given the schema (`loads_scenario` passes the Scenario dataclass), each PATH is first checked
against it (`schema_problem`), so a misspelt field is an error naming the ``--set`` argument, not
the file: ``--set pushes[0].peak_n=20: unknown field (did you mean 'peak_N'?)``.
"""

import dataclasses
import functools
import itertools
import re
import typing
from dataclasses import dataclass

from kernel_drake.config import ScenarioError, excerpt, parse_yaml, unknown_field_hint

_STEP = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)((?:\[\d+\])*)")
MAX_OVERRIDES = 100


def parse_path(path: str) -> list:
    """`pushes[0].peak_N` → ["pushes", 0, "peak_N"]."""
    steps = []
    for part in path.split("."):
        match = _STEP.fullmatch(part)
        if match is None:
            raise ScenarioError(f"--set {excerpt(path)}: not a field path (e.g. pushes[0].peak_N)")
        steps.append(match.group(1))
        steps += [int(i) for i in re.findall(r"\[(\d+)\]", match.group(2))]
    return steps


@dataclass(frozen=True)
class PathProblem:
    """Where a field path leaves its schema: the path `done` so far cannot take `step` — an index
    into something that is not a list, or a name: `fields` are then the fields `done` has (None when
    `done` is no dataclass or Drake config type, so it has no fields at all)."""

    done: str
    step: str | int
    fields: dict | None


@functools.cache
def field_types(kind) -> dict | None:
    """{field: type} of a dataclass or a Drake config type; None for anything else (read it, never change it)."""
    if dataclasses.is_dataclass(kind):
        return typing.get_type_hints(kind)
    fields = getattr(kind, "__fields__", None)
    return {f.name: f.type for f in fields} if isinstance(fields, tuple) else None


def schema_problem(steps: list, schema) -> PathProblem | None:
    """None if the steps of a field path (`parse_path`) name a field of `schema` (a dataclass),
    else where they leave it."""
    kind, done = schema, ""
    for step in steps:
        if isinstance(step, int):
            if typing.get_origin(kind) is not list:
                return PathProblem(done, step, None)
            kind, done = typing.get_args(kind)[0], f"{done}[{step}]"
            continue
        fields = field_types(kind)
        if fields is None or step not in fields:
            return PathProblem(done, step, fields)
        kind, done = fields[step], f"{done}.{step}" if done else step
    return None


def _check_against(schema, override: str, steps: list) -> None:
    """A misspelt field name of `override` is an error whose source is the ``--set`` argument (other
    problems are left to the loader, which says them as for the file)."""
    problem = schema_problem(steps, schema)
    if problem is not None and problem.fields is not None:
        raise ScenarioError(
            f"unknown field{unknown_field_hint(problem.step, problem.fields)}", source=set_argument(override)
        )


def set_argument(override: str) -> str:
    """``--set PATH=VALUE`` as an error's source (a long value cut short)."""
    return "--set " + (override if len(override) <= 80 else override[:72] + " …")


def _child(node, key, path: str):
    """node[key], creating a mapping (or a list item one past the end) where the file has none."""
    if isinstance(key, int):
        if not isinstance(node, list):
            raise ScenarioError(f"--set {path}: [{key}] indexes something that is not a list")
        if key == len(node):
            node.append({})
        if key >= len(node):
            raise ScenarioError(
                f"--set {path}: index {key}, but the file gives {len(node)} item(s) there; "
                "set the whole list (PATH=[...])"
            )
        return node
    if not isinstance(node, dict):
        raise ScenarioError(f"--set {path}: {key!r} is inside something that is not a mapping")
    return node


def apply(tree, overrides, *, schema=None):
    """A copy of the YAML tree `tree` (a dict, or None for an empty file) with the overrides applied
    (`tree` is not changed: the mappings and lists on the overrides' paths are copied); an error
    names the override (the loader attaches the file). With `schema` (a dataclass) every field path
    is checked against it first: an unknown field is an error of the ``--set`` argument alone."""
    if len(overrides) > MAX_OVERRIDES:
        raise ScenarioError(f"--set: {len(overrides)} overrides, more than {MAX_OVERRIDES}")
    tree = {} if tree is None else _copy(tree)  # `tree` itself is left as it is: what changes is copied
    for override in overrides:
        path, equals, text = override.partition("=")
        if not equals:
            raise ScenarioError(f"--set {excerpt(override)}: expected PATH=VALUE")
        steps = parse_path(path.strip())
        if schema is not None:
            _check_against(schema, override, steps)
        value = _value(text, path)
        node = tree
        for step, following in itertools.pairwise(steps):
            node = _child(node, step, path)
            if isinstance(step, str) and step not in node:
                node[step] = [] if isinstance(following, int) else {}
            node[step] = _copy(node[step])
            node = node[step]
        _child(node, steps[-1], path)[steps[-1]] = value
    return tree


@functools.lru_cache(maxsize=4096)
def _value(text: str, path: str):
    """The YAML value of an override, parsed once per text (shared: the tree copies what it changes,
    the loader changes nothing)."""
    return parse_yaml(text, source=f"--set {path}", error=ScenarioError)


def _copy(node):
    """A shallow copy of a mapping or a list on an override's path (anything else as it is)."""
    return dict(node) if isinstance(node, dict) else list(node) if isinstance(node, list) else node
