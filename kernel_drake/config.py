"""Reading typed configuration files (scenarios, and whatever else is a dataclass loaded from YAML).

* `read_text`: a regular file of bounded size, as UTF-8 text.
* `parse_yaml`: the YAML tree, bounded: no duplicate keys (YAML says they are an error; PyYAML
  keeps the last silently), a bounded nesting depth and node count (aliases counted each time
  they are used, so an alias bomb is refused before anything expands it).
* `load_typed`: Drake's `yaml_load_typed` on one mapping of that tree, for one dataclass (or
  Drake config type), its errors turned into one line naming the field, with the closest valid
  name for an unknown one.
* `check_number`, `check_list`: field checks shared by the config dataclasses' `validate`.

Every error is a `ConfigError` (or the subclass a caller passes) whose message is one line,
``<source>: <field>: <reason>``, quoting at most a short excerpt of any value. The checks raise it
with the field and the reason only; the file (`source`) is attached once, where the file is
loaded or its configuration is used (`attached(source)`), not passed through every check.
"""

from __future__ import annotations

import contextlib
import copy
import dataclasses
import difflib
import functools
import math
import sys
import types
import typing
from pathlib import Path

import yaml
from pydrake.common.yaml import yaml_load_typed

MAX_FILE_BYTES = 1_000_000  # a scenario is a few kB
MAX_DEPTH = 20  # mappings and lists nested in each other
MAX_NODES = 100_000  # values in the tree, aliases counted each time they are used
MAX_MAGNITUDE = 1e12  # no field means anything beyond this; it also keeps products of gains finite
MAX_LIST = 1000  # values in one list field (a joint per entry, at most)
EXCERPT_CHARS = 60


class InputError(ValueError):
    """Input that cannot be run (a file, a field, a model, a configuration); the message is one
    line naming where the mistake is. The command line turns it into exit code 2."""


class ConfigError(InputError):
    """A configuration that cannot be used; the message is ``<source>: <field>: <reason>``, where
    `source` (the file) is attached by `attached` unless given here."""

    def __init__(self, message: str, *, source: str | None = None):
        super().__init__(message)
        self.message, self.source = message, source

    def __str__(self) -> str:
        return f"{self.source}: {self.message}" if self.source else self.message


class ScenarioError(ConfigError):
    """A scenario that cannot be run; the message names the file, the field and the reason."""


class StoppedEarly(RuntimeError):
    """Work that started and could not finish (a study whose cluster stopped answering); the message
    is one line saying why. What was done is written; the command line turns it into exit code 3."""


def excerpt(value) -> str:
    """repr(value), cut to a short excerpt."""
    text = repr(value)
    return text if len(text) <= EXCERPT_CHARS else text[: EXCERPT_CHARS - 5] + " …" + text[-3:]


def field_error(name: str, reason: str, error: type[ConfigError] = ConfigError) -> ConfigError:
    """An `error` saying `<field>: <reason>` (the file is attached by `attached`)."""
    return error(f"{name or '<root>'}: {reason}")


@contextlib.contextmanager
def attached(source):
    """Inside: a `ConfigError` that names no file gets `source` (a file's path, or a name such as
    ``<scenario>`` or ``--set``) as its file."""
    try:
        yield
    except ConfigError as error:
        if error.source is None:
            error.source = str(source)
        raise


def read_text(path, *, error: type[ConfigError] = ConfigError, max_bytes: int = MAX_FILE_BYTES) -> str:
    """The text of the regular file at `path` (at most `max_bytes`)."""
    path = Path(path)
    if not path.exists():
        raise error("file not found", source=str(path))
    if not path.is_file():
        raise error("not a regular file", source=str(path))
    size = path.stat().st_size
    if size > max_bytes:
        raise error(f"{size:,} bytes, more than the {max_bytes:,} a configuration file may have", source=str(path))
    try:
        with open(path, "rb") as f:
            data = f.read(max_bytes + 1)
        if len(data) > max_bytes:  # a file that grew, or a special file reporting size 0
            raise error(f"more than the {max_bytes:,} bytes a configuration file may have", source=str(path))
        return data.decode("utf-8")
    except (OSError, UnicodeDecodeError) as failure:
        raise error(f"cannot read: {' '.join(str(failure).split())[:200]}", source=str(path)) from None


class _StrictLoader(yaml.SafeLoader):
    """SafeLoader that refuses duplicate keys."""

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)
            if not isinstance(key, (str, int, float, bool)):
                continue  # an unhashable key: SafeLoader itself refuses it
            if key in seen:
                mark = key_node.start_mark
                raise yaml.constructor.ConstructorError(
                    None, None, f"duplicate key {excerpt(key)} (line {mark.line + 1})", mark
                )
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


def _check_size(node, source: str, error) -> None:
    """Depth ≤ MAX_DEPTH and ≤ MAX_NODES values, aliases counted at each use (iterative)."""
    count, stack = 0, [(node, 0)]
    while stack:
        value, depth = stack.pop()
        count += 1
        if count > MAX_NODES:
            raise error(f"more than {MAX_NODES:,} values (aliases counted at each use)", source=source)
        if isinstance(value, (dict, list)):
            if depth >= MAX_DEPTH:
                raise error(f"nested deeper than {MAX_DEPTH} levels", source=source)
            items = value.values() if isinstance(value, dict) else value
            stack.extend((child, depth + 1) for child in items)


def parse_yaml(text: str, *, source: str, error: type[ConfigError] = ConfigError):
    """The YAML tree of `text` (None for an empty document), bounded as the module docstring says."""
    if len(text) > MAX_FILE_BYTES:
        raise error(f"{len(text):,} characters, more than the {MAX_FILE_BYTES:,} allowed", source=source)
    try:
        tree = yaml.load(text, Loader=_StrictLoader)
    except yaml.YAMLError as failure:
        mark = getattr(failure, "problem_mark", None)
        where = f"line {mark.line + 1}: " if mark is not None else ""
        problem = getattr(failure, "problem", None) or str(failure)
        raise error(f"{where}not valid YAML ({' '.join(str(problem).split())[:200]})", source=source) from None
    except RecursionError:
        raise error(f"nested deeper than {MAX_DEPTH} levels", source=source) from None
    except ValueError as failure:  # e.g. an integer of more digits than Python converts
        reason = " ".join(str(failure).split())
        if "Exceeds the limit" in reason:
            reason = f"a number has more than {sys.get_int_max_str_digits()} digits"
        raise error(f"not valid YAML ({reason[:200]})", source=source) from None
    _check_size(tree, source, error)
    return tree


def _drake_field(message: str) -> str | None:
    """The field that a `yaml_load_typed` message names ("... value for 'period_s' ..."), if any."""
    marker = " value for '"
    if marker in message:
        return message.split(marker, 1)[1].split("'", 1)[0]
    return None


def _reason(failure: Exception, value) -> str:
    """One short line for a `yaml_load_typed` failure on `value` (the field's YAML value)."""
    message = " ".join(str(failure).split())
    if " value for '" in message:  # "Expected a <class 'float'> value for 'x' but instead got ... "
        expected = message.split("<class '", 1)[-1].split("'", 1)[0]
        return f"expected {expected}, got {excerpt(value)}"
    for prefix, expected in (
        ("could not convert string to float: ", "a float"),
        ("invalid literal for int() with base 10: ", "an int"),
        ("int too large to convert to float", "a float"),
        ("object is not iterable", "a list"),
    ):
        if prefix in message:
            return f"expected {expected}, got {excerpt(value)}"
    return message[:120] if message else type(failure).__name__


def _unknown_fields(message: str) -> list[str] | None:
    if "were unknown to the schema" not in message:
        return None
    inside = message.split("[", 1)[-1].rsplit("]", 1)[0]
    return [name.strip().strip("'\"") for name in inside.split(",")]


def field_names(schema) -> list[str]:
    """The field names of a dataclass or a Drake config type."""
    fields = getattr(schema, "__dataclass_fields__", None)
    return list(fields) if fields is not None else [f.name for f in schema.__fields__]


def unknown_field_hint(name: str, names) -> str:
    """What follows "unknown field" for `name`: the closest of `names` (" (did you mean 'x'?)"), else
    all of them ("; fields: a, b")."""
    names = list(names)
    close = difflib.get_close_matches(name, names, n=1, cutoff=0.6)
    close = close or [f for f in names if f.lower() == name.lower()]
    return f" (did you mean {close[0]!r}?)" if close else f"; fields: {', '.join(names)}"


def _unknown(where, names, schema, error) -> ConfigError:
    name = names[0]
    hint = unknown_field_hint(name, field_names(schema))
    return field_error(f"{where}.{name}" if where else name, f"unknown field{hint}", error)


_DUMPER = getattr(yaml, "CSafeDumper", yaml.SafeDumper)  # libyaml's emitter where PyYAML has it: the same YAML


def _dump(node) -> str:
    """`yaml.safe_dump(node)`, by libyaml where it is there (a study types thousands of sections)."""
    return yaml.dump(node, Dumper=_DUMPER)


def load_typed(schema, node, *, where: str, error: type[ConfigError] = ConfigError, defaults=None):
    """`schema` loaded from the mapping `node` (at the field path `where`) by Drake's
    `yaml_load_typed`, over `defaults` (default: `schema()`); errors as one line naming the field."""
    if not isinstance(node, dict):
        raise field_error(where, f"expected a mapping, got {excerpt(node)}", error)
    for key in node:
        if not isinstance(key, str):
            raise field_error(where, f"a key must be a field name, got {excerpt(key)}", error)
    try:
        return yaml_load_typed(schema=schema, data=_dump(node), defaults=schema() if defaults is None else defaults)
    except Exception as failure:
        message = " ".join(str(failure).split())
        names = _unknown_fields(message)
        if names:
            raise _unknown(where, names, schema, error) from None
        raise _failing_field(schema, node, where, error, failure) from None


def _field_type(schema, name: str):
    """The declared type of field `name` of a dataclass or a Drake config type (None if unknown)."""
    try:
        if hasattr(schema, "__dataclass_fields__"):
            return typing.get_type_hints(schema).get(name)
        return next((f.type for f in schema.__fields__ if f.name == name), None)
    except Exception:  # an annotation that does not resolve: no nested path
        return None


def _has_fields(kind) -> bool:
    return isinstance(kind, type) and (hasattr(kind, "__dataclass_fields__") or hasattr(kind, "__fields__"))


def _load_alone(schema, key, value) -> Exception | None:
    """The failure of loading `{key: value}` alone into `schema`, or None."""
    try:
        yaml_load_typed(schema=schema, data=yaml.safe_dump({key: value}), defaults=schema())
    except Exception as failure:
        return failure
    return None


def _failing_field(schema, node: dict, where: str, error, failure: Exception) -> ConfigError:
    """The error naming the innermost field of `node` that fails (a nested section's field, a
    list's entry), found by loading one key, then one entry, at a time."""
    for key, value in node.items():
        inner = _load_alone(schema, key, value)
        if inner is None:
            continue
        name, kind = f"{where}.{key}" if where else str(key), _field_type(schema, key)
        if isinstance(value, dict) and _has_fields(kind):
            try:
                load_typed(kind, value, where=name, error=error)
            except ConfigError as nested:
                return nested
        if isinstance(value, list) and typing.get_origin(kind) is list:
            items = typing.get_args(kind)
            for i, item in enumerate(value):
                entry = _load_alone(schema, key, [item])
                if entry is None:
                    continue
                if isinstance(item, dict) and items and _has_fields(items[0]):
                    try:
                        load_typed(items[0], item, where=f"{name}[{i}]", error=error)
                    except ConfigError as nested:
                        return nested
                return field_error(f"{name}[{i}]", _reason(entry, item), error)
        return field_error(name, _reason(inner, value), error)
    leaf = _drake_field(" ".join(str(failure).split()))
    value = node.get(leaf, node) if leaf is not None else node
    name = f"{where}.{leaf}" if where and leaf else (leaf or where)
    return field_error(name, _reason(failure, value), error)


@functools.cache
def _hints(kind) -> dict:
    return typing.get_type_hints(kind)


def _type_text(kind) -> str:
    return getattr(kind, "__name__", None) or str(kind).replace("typing.", "")


def _mismatch(value, kind, name: str) -> tuple[str, str] | None:
    """(field path, reason) of the first place where `value` is not of the declared type `kind`, or None."""
    origin, args = typing.get_origin(kind), typing.get_args(kind)
    if kind is typing.Any:
        return None
    if origin in (typing.Union, types.UnionType):
        found = [_mismatch(value, arg, name) for arg in args]
        return None if None in found else (name, f"expected {' or '.join(map(_type_text, args))}, got {excerpt(value)}")
    if origin in (list, tuple, dict):
        if not isinstance(value, origin):
            return name, f"expected a {origin.__name__}, got {excerpt(value)}"
        if origin is dict:
            items = [(f"{name}.{k}", v, args[1] if args else typing.Any) for k, v in value.items()]
        else:
            item = args[0] if args and (origin is list or args[-1] is Ellipsis) else typing.Any
            items = [(f"{name}[{i}]", v, item) for i, v in enumerate(value)]
        return next(filter(None, (_mismatch(v, k, n) for n, v, k in items)), None)
    if kind is float:
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
    elif kind is int:
        ok = isinstance(value, int) and not isinstance(value, bool)
    else:
        ok = not isinstance(kind, type) or isinstance(value, kind)
    if not ok:
        return name, f"expected {_type_text(kind)}, got {excerpt(value)}"
    return _field_mismatch(value, name) if dataclasses.is_dataclass(kind) else None


def _field_mismatch(obj, where: str) -> tuple[str, str] | None:
    for f in dataclasses.fields(obj):
        name = f"{where}.{f.name}" if where else f.name
        found = _mismatch(getattr(obj, f.name), _hints(type(obj)).get(f.name, typing.Any), name)
        if found:
            return found
    return None


def plain(obj):
    """`dataclasses.asdict(obj)`, the same dict, made faster: nested dataclasses as dicts, lists,
    tuples and mappings walked, numbers, strings and None as they are, anything else deep-copied."""
    if obj is None or isinstance(obj, (str, int, float)):
        return obj
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: plain(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, list):
        return [plain(value) for value in obj]
    if isinstance(obj, tuple):
        values = [plain(value) for value in obj]
        return type(obj)(*values) if hasattr(obj, "_fields") else type(obj)(values)
    if isinstance(obj, dict):
        return type(obj)((plain(key), plain(value)) for key, value in obj.items())
    return copy.deepcopy(obj)


def check_types(obj, *, where: str = "", error: type[ConfigError] = ConfigError) -> None:
    """Every field of the dataclass `obj`, nested ones and list entries too, holds a value of its
    declared type (what the file loader would have made of YAML; a float field takes an int, no
    field takes a bool it did not declare): for fields set from Python. Drake's config types check
    their own fields when set."""
    found = _field_mismatch(obj, where)
    if found:
        raise field_error(*found, error)


def check_number(name, value, *, positive=False, non_negative=False, error=ConfigError) -> None:
    """A finite number within ±MAX_MAGNITUDE (and > 0 or ≥ 0 if asked)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise field_error(name, f"expected a number, got {excerpt(value)}", error)
    if not math.isfinite(value):
        raise field_error(name, f"must be finite, got {value!r}", error)
    if abs(value) > MAX_MAGNITUDE:
        raise field_error(name, f"{value:g} is beyond ±{MAX_MAGNITUDE:g}", error)
    if positive and value <= 0:
        raise field_error(name, f"must be positive, got {value!r}", error)
    if non_negative and value < 0:
        raise field_error(name, f"must not be negative, got {value!r}", error)


def check_list(name, values, *, length=None, allow_empty=False, error=ConfigError) -> None:
    """A list of numbers (of `length`, or empty if allowed), each as `check_number` wants."""
    if allow_empty and len(values) == 0:
        return
    if len(values) > MAX_LIST:
        raise field_error(name, f"{len(values):,} values, more than {MAX_LIST}", error)
    if length is not None and len(values) != length:
        raise field_error(name, f"expected {length} values, got {len(values)}", error)
    for i, v in enumerate(values):
        check_number(f"{name}[{i}]", v, error=error)


def check_choice(name, value, choices, error=ConfigError) -> None:
    """`value` is one of `choices`; otherwise say which ones, and the closest."""
    if value not in choices:
        close = difflib.get_close_matches(str(value), [str(c) for c in choices], n=1, cutoff=0.6)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise field_error(name, f"unknown {excerpt(value)}{hint}; one of {', '.join(map(str, choices))}", error)


# The checks the scenario's config dataclasses use (each in the module of the system it configures).
def scenario_error(name: str, reason: str) -> ScenarioError:
    """A `ScenarioError` saying `<field>: <reason>`."""
    return field_error(name, reason, ScenarioError)


def scenario_number(name, value, **kwargs) -> None:
    """`check_number` for a scenario field."""
    check_number(name, value, error=ScenarioError, **kwargs)


def scenario_numbers(name, values, **kwargs) -> None:
    """`check_list` for a scenario field."""
    check_list(name, values, error=ScenarioError, **kwargs)


def scenario_choice(name, value, choices) -> None:
    """`check_choice` for a scenario field."""
    check_choice(name, value, choices, error=ScenarioError)
