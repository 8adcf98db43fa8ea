"""Starting a command: `launch(app)` imports `kernel_drake.apps.<app>` (pydrake and the rest take
seconds) and runs its `main`, so that Ctrl-C at any moment — while the modules import, while the
arguments are parsed, while it runs (`kernel_drake.apps.cli.run_guarded`) — is one line on stderr and
exit code 130, never a traceback. The `kernel-drake` command (`python -m kernel_drake`) starts here;
this module imports nothing heavy, so nothing runs before its guard but the interpreter's start.

While the modules import, Ctrl-C exits at once (`os._exit`: nothing is written yet, nothing to
clean up): a KeyboardInterrupt raised there would surface inside pydrake's initialization as
"ImportError: initialization failed" with a logged stack, not as an interrupt."""

import importlib
import os
import signal
import sys
import threading

EXIT_INTERRUPTED = 128 + signal.SIGINT
INTERRUPTED = "interrupted (Ctrl-C): nothing more written, earlier outputs kept"


def interrupted(prog: str) -> int:
    """Say that `prog` was interrupted (one line on stderr); returns EXIT_INTERRUPTED."""
    print(f"{prog}: {INTERRUPTED}", file=sys.stderr, flush=True)
    return EXIT_INTERRUPTED


def _import_app(app: str, prog: str):
    """The module kernel_drake.apps.<app>, imported with Ctrl-C meaning: say so and exit now."""
    guard = threading.current_thread() is threading.main_thread() and signal.getsignal(signal.SIGINT) not in (
        signal.SIG_IGN,
        None,
    )
    previous = signal.signal(signal.SIGINT, lambda *_: os._exit(interrupted(prog))) if guard else None
    try:
        return importlib.import_module(f"kernel_drake.apps.{app}")
    finally:
        if guard:
            signal.signal(signal.SIGINT, previous)


def launch(app: str, argv=None, prog: str | None = None) -> int:
    """The exit code of `kernel_drake.apps.<app>.main(argv, prog=prog)` (prog None: the app's own
    name); Ctrl-C before its `run_guarded` (importing, parsing) is `interrupted`."""
    prog = prog or app
    main = _import_app(app, prog).main
    try:
        return main(argv, prog=prog)
    except KeyboardInterrupt:
        return interrupted(prog)
