"""Starting a command: `launch(app)` imports `kernel_drake.apps.<app>` (pydrake and the rest take
seconds) and runs its `main`, so that Ctrl-C at any moment — while the modules import, while the
arguments are parsed, while it runs (`kernel_drake.apps.cli.run_guarded`) — is one line on stderr and
exit code 130, never a traceback. The `kernel-drake` command (`python -m kernel_drake`) starts here;
this module imports nothing heavy, so nothing runs before its guard but the interpreter's start.

A command's module imports only what parsing its arguments and checking its inputs need (the
scenario, the shipped files, the outputs: no pydrake beyond its YAML loader); what builds and runs
diagrams it names with `lazy("kernel_drake.sim.builder")` (`kernel_drake.imports`), a module
imported at the first use of one of its names, under the same Ctrl-C guard. So `--help`, `list`, `show` and every input error
answer before pydrake's systems and plants load.

While the modules import, Ctrl-C exits at once (`os._exit`: nothing is written yet, nothing to
clean up): a KeyboardInterrupt raised there would surface inside pydrake's initialization as
"ImportError: initialization failed" with a logged stack, not as an interrupt."""

import contextlib
import importlib
import os
import signal
import sys
import threading

from kernel_drake import imports
from kernel_drake.imports import lazy

__all__ = ["EXIT_INTERRUPTED", "interrupted", "launch", "lazy"]

EXIT_INTERRUPTED = 128 + signal.SIGINT
INTERRUPTED = "interrupted (Ctrl-C): nothing more written, earlier outputs kept"


def interrupted(prog: str) -> int:
    """Say that `prog` was interrupted (one line on stderr); returns EXIT_INTERRUPTED."""
    print(f"{prog}: {INTERRUPTED}", file=sys.stderr, flush=True)
    return EXIT_INTERRUPTED


@contextlib.contextmanager
def _import_guard(prog: str):
    """Ctrl-C while this block imports: say so and exit now (`os._exit`, nothing written yet)."""
    guard = threading.current_thread() is threading.main_thread() and signal.getsignal(signal.SIGINT) not in (
        signal.SIG_IGN,
        None,
    )
    previous = signal.signal(signal.SIGINT, lambda *_: os._exit(interrupted(prog))) if guard else None
    try:
        yield
    finally:
        if guard:
            signal.signal(signal.SIGINT, previous)


def _import_app(app: str, prog: str):
    """The module kernel_drake.apps.<app>, imported with Ctrl-C meaning: say so and exit now."""
    with _import_guard(prog):
        return importlib.import_module(f"kernel_drake.apps.{app}")


def launch(app: str, argv=None, prog: str | None = None) -> int:
    """The exit code of `kernel_drake.apps.<app>.main(argv, prog=prog)` (prog None: the app's own
    name); Ctrl-C before its `run_guarded` (importing, parsing) is `interrupted`."""
    prog = prog or app
    imports.guard = lambda: _import_guard(prog)  # a lazy module loading: the same Ctrl-C meaning
    main = _import_app(app, prog).main
    try:
        return main(argv, prog=prog)
    except KeyboardInterrupt:
        return interrupted(prog)
