"""Modules imported at their first use: `lazy("kernel_drake.sim.builder")` stands for the module,
which is imported when one of its names is first looked up. A light module names the heavy ones
it needs only in some functions (pydrake's plants and systems, scipy, the simulation) this way, so
that importing it — to parse a command's arguments, to load and check a scenario — does not load
them. A `lazy` name is an import like any other: of a module in the same wing or below
(tests/test_architecture.py checks it, as the contracts check the `import` statements).

The stand-in is not in `sys.modules` (a module there that is not loaded yet would be loaded by
whatever walks `sys.modules`, as `inspect.getmodule` does, in the middle of another import).
`guard` is the context in which the import runs: the `kernel-drake` command sets it so that Ctrl-C
while pydrake loads is one line and exit code 130 (`kernel_drake.apps.launch`)."""

import contextlib
import importlib
import sys

guard = contextlib.nullcontext  # a callable returning the context a lazy import runs in


class _Lazy:
    """A module by name, imported at the first use of one of its attributes; then every attribute
    (read, set, deleted) is the module's."""

    def __init__(self, name: str):
        object.__setattr__(self, "_name", name)
        object.__setattr__(self, "_module", None)

    def _load(self):
        module = object.__getattribute__(self, "_module")
        if module is None:
            name = object.__getattribute__(self, "_name")
            module = sys.modules.get(name)
            if module is None:
                with guard():
                    module = importlib.import_module(name)
            object.__setattr__(self, "_module", module)
        return module

    def __getattr__(self, attr):
        return getattr(self._load(), attr)

    def __setattr__(self, attr, value):
        setattr(self._load(), attr, value)

    def __delattr__(self, attr):
        delattr(self._load(), attr)

    def __repr__(self) -> str:
        return f"<module {object.__getattribute__(self, '_name')!r}, imported at first use>"


def lazy(name: str):
    """The module `name` if it is imported already, else its stand-in, which imports it at the
    first use of one of its attributes."""
    return sys.modules.get(name) or _Lazy(name)
