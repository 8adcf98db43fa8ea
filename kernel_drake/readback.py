"""Reading back what the program wrote: untrusted input like any other.

A study's point and timing files, an envelope's trials, a run's `summary.json` and `logs.npz`, a
cached prediction: someone may have truncated, replaced or swapped any of them since. Each is
read through `read_bytes` — a regular file only (opened without waiting, so a FIFO in its place
never blocks; a link is not followed), at most `max_bytes`, read once — and a JSON file through
`read_json`, which also refuses NaN and infinity (`kernel_drake.outputs.write_json` never writes
them) and checks the value against the schema of what wrote it (`check_fields`); a .npz of
named arrays through `read_npz` (no pickled objects).

Every failure is a `ReadBackError`, one line naming the path and the reason; `regular` says
whether the path holds a regular file at all (one that is not may not be replaced by a rerun).
"""

from __future__ import annotations

import io
import json
import math
import os
import stat
import zipfile
from collections.abc import Callable, Mapping
from pathlib import Path

import numpy as np

MAX_JSON_BYTES = 10_000_000  # a point file is a few kB; a summary with every metric well under this
MAX_NPZ_BYTES = 2_000_000_000  # a run's logs: minutes of simulated time at a fine log period


class ReadBackError(ValueError):
    """A file the program wrote cannot be used as it is; the message is one line: path and reason."""

    def __init__(self, path, reason: str, *, regular: bool = True):
        super().__init__(f"{path}: {reason}")
        self.path, self.reason, self.regular = Path(path), reason, regular


def read_bytes(path, max_bytes: int) -> bytes:
    """The bytes of the regular file at `path` (at most `max_bytes`), never blocking on a FIFO."""
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOFOLLOW", 0)
    try:
        fd = os.open(path, flags)
    except FileNotFoundError:
        raise ReadBackError(path, "no such file") from None
    except OSError as error:  # a link (ELOOP with O_NOFOLLOW), no permission, ...
        raise ReadBackError(path, f"cannot open it: {error.strerror}", regular=False) from None
    with os.fdopen(fd, "rb") as file:
        info = os.fstat(file.fileno())
        if not stat.S_ISREG(info.st_mode):
            raise ReadBackError(path, "not a regular file (a FIFO, device or directory)", regular=False)
        if info.st_size > max_bytes:
            raise ReadBackError(path, f"{info.st_size:,} bytes, more than the {max_bytes:,} allowed")
        try:
            data = file.read(max_bytes + 1)
        except OSError as error:
            raise ReadBackError(path, f"cannot read it: {error.strerror}") from None
    if len(data) > max_bytes:  # it grew while we read
        raise ReadBackError(path, f"more than the {max_bytes:,} bytes allowed")
    return data


def _no_constant(name: str):
    raise ValueError(f"{name} is not a JSON number")


def read_json(path, check: Callable[[object], None] | None = None, *, max_bytes: int = MAX_JSON_BYTES):
    """The JSON value in the file at `path`, checked by `check(value)` (which raises ValueError or
    TypeError with the reason); every failure is a `ReadBackError`."""
    data = read_bytes(path, max_bytes)
    try:
        value = json.loads(data.decode("utf-8"), parse_constant=_no_constant)
    except (UnicodeDecodeError, ValueError, RecursionError) as error:
        raise ReadBackError(path, f"not the JSON it was written as: {' '.join(str(error).split())[:200]}") from None
    if check is not None:
        try:
            check(value)
        except (ValueError, TypeError) as error:
            raise ReadBackError(path, f"not as written: {' '.join(str(error).split())[:200]}") from None
    return value


def read_npz(path, *, max_bytes: int = MAX_NPZ_BYTES) -> dict:
    """{name: array} of the .npz file at `path` (`kernel_drake.outputs.write_npz`), read bounded;
    numbers and strings only (nothing pickled)."""
    data = read_bytes(path, max_bytes)
    try:
        with np.load(io.BytesIO(data), allow_pickle=False) as arrays:
            return {name: arrays[name] for name in arrays.files}
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile) as error:
        raise ReadBackError(path, f"not the arrays it was written as: {' '.join(str(error).split())[:200]}") from None


def _type_name(kinds) -> str:
    kinds = kinds if isinstance(kinds, tuple) else (kinds,)
    return " or ".join("null" if k is type(None) else k.__name__ for k in kinds)


def check_fields(value, fields: Mapping[str, type | tuple], *, where: str = "the file") -> dict:
    """`value` is a mapping with exactly the keys of `fields`, each of its type(s) (a bool is not a
    number; a float is finite); returns it. Raises TypeError/ValueError with the reason."""
    if not isinstance(value, dict):
        raise TypeError(f"{where} is a {type(value).__name__}, not a mapping")
    if set(value) != set(fields):
        missing, extra = sorted(set(fields) - set(value)), sorted(set(value) - set(fields))
        raise ValueError(f"{where}: " + "; ".join(
            [f"missing {', '.join(missing)}"] * bool(missing) + [f"unknown {', '.join(extra)[:100]}"] * bool(extra)))  # fmt: skip
    for name, kinds in fields.items():
        item = value[name]
        wanted = kinds if isinstance(kinds, tuple) else (kinds,)
        if (isinstance(item, bool) and bool not in wanted) or not isinstance(item, wanted):
            raise TypeError(f"{where}: {name} is a {type(item).__name__}, not {_type_name(kinds)}")
        if isinstance(item, float) and not math.isfinite(item):
            raise ValueError(f"{where}: {name} is not finite")
    return value
