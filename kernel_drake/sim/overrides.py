"""Overrides of a scenario's fields without editing its file: ``--set pushes[0].peak_N=20``.

Each override is ``PATH=VALUE``: PATH a dotted field path into the scenario, with ``[i]`` for a
list item (``kernel.anchor``, ``pushes[0].peak_N``, ``arm.q0_rad[6]``); VALUE YAML (``20``,
``projected``, ``[0.1, 0, 0]``, ``{direction: left}``). They are applied to the file's YAML tree
before it is typed and validated, so an override is checked exactly like the file (an unknown
field names the closest valid one) — the way Drake's hardware_sim takes `--scenario_text`. An
index one past a list's end appends an item (``pushes[0].peak_N=20`` on a file without pushes
adds a default push with that peak).
"""

import itertools
import re

from kernel_drake.config import ScenarioError, excerpt, parse_yaml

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


def apply(tree, overrides):
    """The YAML tree `tree` (a dict, or None for an empty file) with the overrides applied; an error
    names the override (the loader attaches the file)."""
    if len(overrides) > MAX_OVERRIDES:
        raise ScenarioError(f"--set: {len(overrides)} overrides, more than {MAX_OVERRIDES}")
    tree = {} if tree is None else tree
    for override in overrides:
        path, equals, text = override.partition("=")
        if not equals:
            raise ScenarioError(f"--set {excerpt(override)}: expected PATH=VALUE")
        steps = parse_path(path.strip())
        value = parse_yaml(text, source=f"--set {path}", error=ScenarioError)
        node = tree
        for step, following in itertools.pairwise(steps):
            node = _child(node, step, path)
            if isinstance(step, str) and step not in node:
                node[step] = [] if isinstance(following, int) else {}
            node = node[step]
        _child(node, steps[-1], path)[steps[-1]] = value
    return tree
