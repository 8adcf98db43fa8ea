"""Writing outputs: all of a run's files together or none, and never over anything we did not write.

* `OutputDirectory(path)` (a context manager): write into `staging`, a hidden directory beside
  the target. On success the staging directory takes the target's place in one atomic step
  (Linux `renameat2(RENAME_EXCHANGE)`; elsewhere two renames) and the previous outputs are
  removed; on any failure — an exception, Ctrl-C, SIGTERM — the staging directory is removed and
  the target is untouched. A SIGKILL leaves the previous outputs or the complete new ones, and at
  most a hidden staging directory, which the next run beside it removes.
* The target may be absent, an empty directory, or a directory of outputs we wrote (it holds the
  marker `MARKER`); anything else — a regular file, a FIFO, a device, someone else's directory —
  is refused with an `OutputError` before anything is written.
* `OutputDirectory(path, carry=("studies",))`: the regular files of the previous outputs' `studies/`
  start in the staging directory too, hard-linked (the previous outputs stay as they are): a
  command's point store (`compare-hardware`), reused by a rerun and replaced with the rest.
* `write_file(path, write)`: one file, written beside its target and renamed over it; the
  target may be absent or a regular file, nothing else (never a FIFO or a device).
* `write_json`: JSON without NaN or infinity (they become null: JSON has no such numbers).
* `write_npz`: named arrays as one compressed .npz (a run's logs, a study point's).
* `markdown_table`: a GitHub-flavoured Markdown table (summary.md, compare.md and the other reports).
* `wrote_line`: the one line a command ends on, naming the folder and what it holds.

Every failure is an `OutputError`, one line naming the path and the reason (exit code 4).
"""

from __future__ import annotations

import contextlib
import ctypes
import json
import math
import os
import shutil
import stat
import tempfile
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path

import numpy as np

MARKER = ".kernel_drake_outputs"
_STAGING = ".staging-"
_AT_FDCWD, _RENAME_EXCHANGE = -100, 2


class OutputError(OSError):
    """An output cannot be written; the message is one line naming the path and the reason."""


def _reason(error: OSError) -> str:
    return error.strerror or " ".join(str(error).split())


def _check_target_directory(target: Path) -> None:
    if not target.exists() and not target.is_symlink():
        return
    mode = target.lstat().st_mode
    if stat.S_ISLNK(mode) or not stat.S_ISDIR(mode):
        kind = "a symbolic link" if stat.S_ISLNK(mode) else "not a directory"
        raise OutputError(f"{target}: exists and is {kind}; give a directory for the outputs")
    if any(target.iterdir()) and not (target / MARKER).is_file():
        raise OutputError(f"{target}: a directory kernel_drake did not write (no {MARKER}); give a new or empty one")


def _remove_stale_staging(target: Path) -> None:
    """Staging directories of runs beside `target` that were killed (their process is gone)."""
    for old in target.parent.glob(f".{target.name}{_STAGING}*"):
        pid = old.name.rsplit("-", 2)[-2]
        if not pid.isdigit() or not (old / MARKER).is_file():
            continue
        try:
            os.kill(int(pid), 0)
        except ProcessLookupError:
            shutil.rmtree(old, ignore_errors=True)
        except PermissionError:
            pass


def _exchange(a: Path, b: Path) -> bool:
    """Swap two paths in one atomic step (Linux); False where the system cannot."""
    try:
        renameat2 = ctypes.CDLL(None, use_errno=True).renameat2
    except (AttributeError, OSError):
        return False
    if renameat2(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) == 0:
        return True
    error = ctypes.get_errno()
    if error in (22, 38, 95):  # EINVAL, ENOSYS, EOPNOTSUPP: not supported here
        return False
    raise OSError(error, os.strerror(error), str(b))


def _commit(staging: Path, target: Path) -> None:
    if not target.exists():
        os.rename(staging, target)
        return
    if not _exchange(staging, target):
        backup = staging.with_name(staging.name + "-old")
        os.rename(target, backup)
        os.rename(staging, target)
        staging = backup
    shutil.rmtree(staging, ignore_errors=True)  # the previous outputs, now at the staging path


def _carry(target: Path, staging: Path, names: Sequence[str]) -> None:
    """The regular files under `target/<name>` (each of `names`) into `staging/<name>`, hard-linked
    (copied where the filesystem has no links): a link, a FIFO or a device there is left behind."""
    for name in names:
        source = target / name
        try:
            if not stat.S_ISDIR(source.lstat().st_mode):
                continue
        except FileNotFoundError:
            continue
        for folder, dirs, files in os.walk(source):  # never into a link to a directory
            here = Path(folder)
            into = staging / here.relative_to(target)
            into.mkdir(exist_ok=True)
            dirs[:] = [d for d in dirs if stat.S_ISDIR((here / d).lstat().st_mode)]
            for file in files:
                if stat.S_ISREG((here / file).lstat().st_mode):
                    try:
                        os.link(here / file, into / file, follow_symlinks=False)
                    except OSError:
                        shutil.copyfile(here / file, into / file, follow_symlinks=False)


class OutputDirectory:
    """`with OutputDirectory(path) as staging:` write the outputs into `staging` (a Path).

    `carry`: subdirectories of the previous outputs (a study's point store, `studies`) whose
    regular files start in `staging` too (hard links: the previous outputs stay as they are), so
    that a rerun reuses them; what the run writes there replaces its link, never the file."""

    def __init__(self, path, *, carry: Sequence[str] = ()):
        self.target = Path(path).absolute()
        self.staging: Path | None = None
        self.carry = tuple(carry)

    def check(self) -> OutputDirectory:
        """Raise OutputError now if the target cannot take the outputs (a file, a link, a directory
        kernel_drake did not write), before any work is done for them; returns self."""
        _check_target_directory(self.target)
        return self

    def __enter__(self) -> Path:
        _check_target_directory(self.target)
        try:
            self.target.parent.mkdir(parents=True, exist_ok=True)
            _remove_stale_staging(self.target)
            prefix = f".{self.target.name}{_STAGING}{os.getpid()}-"
            self.staging = Path(tempfile.mkdtemp(prefix=prefix, dir=self.target.parent))
            (self.staging / MARKER).write_text("outputs of kernel_drake; the directory is replaced as a whole\n")
            if self.target.is_dir():
                _carry(self.target, self.staging, self.carry)
        except OSError as error:
            self._discard()
            raise OutputError(f"{self.target}: cannot write here: {_reason(error)}") from None
        except BaseException:  # Ctrl-C or SIGTERM after the staging directory was made: no `with` body to end it
            self._discard()
            raise
        return self.staging

    def __exit__(self, kind, value, traceback) -> bool:
        if kind is not None:
            self._discard()
            if isinstance(value, OSError) and not isinstance(value, OutputError):
                raise OutputError(f"{self.target}: writing the outputs failed: {_reason(value)}") from None
            return False
        try:
            self.staging.chmod(0o777 & ~_umask())  # mkdtemp makes 0700; give the usual mode
            _commit(self.staging, self.target)
        except OSError as error:
            self._discard()
            raise OutputError(f"{self.target}: cannot replace the outputs: {_reason(error)}") from None
        return False

    def _discard(self) -> None:
        if self.staging is not None:
            shutil.rmtree(self.staging, ignore_errors=True)


def _umask() -> int:
    umask = os.umask(0)
    os.umask(umask)
    return umask


def write_file(path, write: Callable[[Path], object]) -> Path:
    """Write one file through `write(tmp_path)` beside `path`, then rename it over `path` (which
    may be absent or a regular file). A reader never sees a half-written file."""
    path = Path(path)
    if path.is_symlink() or (path.exists() and not path.is_file()):
        raise OutputError(f"{path}: exists and is not a regular file; give a file path")
    tmp = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
        os.close(fd)
        write(Path(tmp))
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the file the usual mode
        os.replace(tmp, path)
    except OSError as error:
        raise OutputError(f"{path}: cannot write: {_reason(error)}") from None
    finally:
        if tmp is not None:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(tmp)
    return path


def finite_json(obj):
    """`obj` with every NaN or infinite float replaced by None (JSON has no such numbers)."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {key: finite_json(value) for key, value in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [finite_json(value) for value in obj]
    return obj


def write_json(path, obj) -> Path:
    """Write `obj` as indented JSON to `path` (NaN and infinities as null), atomically like `write_file`."""
    text = json.dumps(finite_json(obj), indent=2, allow_nan=False) + "\n"
    return write_file(path, lambda p: p.write_text(text))


def write_npz(path, arrays) -> Path:
    """`arrays` ({name: array}) as one compressed .npz file, written atomically (`write_file`)."""

    def write(p):
        with open(p, "wb") as f:
            np.savez_compressed(f, **arrays)

    return write_file(path, write)


def markdown_table(header: Sequence[str], rows: Iterable[Sequence[object]]) -> str:
    """A GitHub-flavoured Markdown table; cells are written with str() (format them first).

    A `|` inside a cell is escaped so that it does not split the cell.
    """

    def line(cells) -> str:
        return "| " + " | ".join(str(cell).replace("|", "\\|") for cell in cells) + " |"

    lines = [line(header), "|" + "---|" * len(header)]
    lines += [line(row) for row in rows]
    return "\n".join(lines)


def wrote_line(directory, names: Iterable[str]) -> str:
    """ "wrote /abs/out/drill/ (drill.json, drill.md, drill_kernel.html, 7 figures)": the folder and the
    files `names` (the PNG figures counted, the marker left out)."""
    names = sorted(n for n in names if n != MARKER)
    figures = sum(n.endswith(".png") for n in names)
    listed = [n for n in names if not n.endswith(".png")] + [f"{figures} figure{'s' * (figures != 1)}"] * bool(figures)
    return f"wrote {Path(directory).absolute()}/ ({', '.join(listed)})"
