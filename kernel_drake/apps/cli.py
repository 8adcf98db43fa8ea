r"""What the `kernel-drake` commands share: one line on stderr and one exit code for everything that can go wrong.

| exit | meaning |
|---|---|
| 0 | done; every output written |
| 2 | bad input (a file, a field, an argument): nothing run, nothing written |
| 3 | the run started but stopped early (blew up, left the joint ranges, failed in Drake; a study's cluster stopped answering): its outputs up to then are written |
| 4 | an output could not be written (a path that is not ours, read-only, full): the previous outputs are kept |
| 130, 143 | interrupted (Ctrl-C) or terminated (SIGTERM): the previous outputs are kept, no temporary file is left |
| 141 | the reader of stdout went away (`kernel-drake run … --json \| head`): the outputs are written, the rest of the printout is dropped quietly |

`ArgumentParser` reports a bad argument in the same one-line form as a bad file.
"""

import argparse
import contextlib
import json
import os
import signal
import sys
import threading
from collections.abc import Callable

from kernel_drake.apps.launch import interrupted
from kernel_drake.config import InputError, StoppedEarly
from kernel_drake.outputs import OutputError, finite_json

# Errors that mean "the input cannot be run", each with a message naming file, field and reason
# (the library's InputError: ConfigError and ScenarioError, ArmModelError, SingularConfigurationError).
INPUT_ERRORS = (InputError,)
EXIT_BAD_INPUT = 2
EXIT_RUN_FAILED = 3
EXIT_OUTPUT_FAILED = 4

EXIT_TERMINATED = 128 + signal.SIGTERM
EXIT_BROKEN_PIPE = 128 + signal.SIGPIPE  # what a shell reports for a tool that a closed pipe stopped


class Terminated(BaseException):
    """SIGTERM, raised where the program is (like KeyboardInterrupt for Ctrl-C)."""


def _terminate(signum, frame):
    raise Terminated()


class ArgumentParser(argparse.ArgumentParser):
    """argparse, whose errors are one line `<prog>: <argument>: <reason>` and exit 2 (no usage)."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("formatter_class", argparse.RawDescriptionHelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message: str):
        """Print `<prog>: <message>` as one line on stderr and exit with `EXIT_BAD_INPUT` (2)."""
        print(f"{self.prog}: {' '.join(message.split())}", file=sys.stderr)
        sys.exit(EXIT_BAD_INPUT)


def _one_line(prog: str, message) -> None:
    print(f"{prog}: {' '.join(str(message).split())}", file=sys.stderr)


def _drop_stdout() -> None:
    """Point stdout at the null device, so that nothing more (not even the flush at exit) writes to
    a pipe whose reader has gone (Python's documented answer to SIGPIPE)."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())
    os.close(devnull)


def run_guarded(prog: str, body: Callable[[], int]) -> int:
    """Run `body()` and return its exit code; every failure of the table above becomes one line
    `prog: <message>` on stderr and its exit code. SIGTERM is handled for the call."""
    main_thread = threading.current_thread() is threading.main_thread()  # signals go to the main thread
    previous = signal.signal(signal.SIGTERM, _terminate) if main_thread else None
    try:
        code = body()
        sys.stdout.flush()  # a closed pipe shows here, not in the interpreter's flush at exit
        return code
    except BrokenPipeError:
        _drop_stdout()
        return EXIT_BROKEN_PIPE
    except INPUT_ERRORS as error:
        _one_line(prog, error)
        return EXIT_BAD_INPUT
    except OutputError as error:
        _one_line(prog, error)
        return EXIT_OUTPUT_FAILED
    except StoppedEarly as error:
        _one_line(prog, error)
        return EXIT_RUN_FAILED
    except KeyboardInterrupt:
        return interrupted(prog)
    except Terminated:
        _one_line(prog, "terminated (SIGTERM): nothing more written, earlier outputs kept")
        return EXIT_TERMINATED
    finally:
        if main_thread:
            signal.signal(signal.SIGTERM, previous)


def run_status(prog: str, source, summary: dict) -> int:
    """0, or (a run that stopped early) one line saying why and EXIT_RUN_FAILED."""
    stopped = summary["stats"].get("stopped_early")
    if not stopped:
        return 0
    _one_line(prog, f"{source}: {stopped['reason']} (outputs written up to then)")
    return EXIT_RUN_FAILED


def positive_seconds(text: str) -> float:
    """An argparse type: a positive, finite duration in seconds (the scenario's bounds apply too)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of seconds, got {text[:40]!r}") from None
    if not 0 < value < float("inf"):
        raise argparse.ArgumentTypeError(f"must be positive and finite, got {text[:40]!r}")
    return value


def count(low: int, high: int, what: str) -> Callable[[str], int]:
    """An argparse type: a whole number of `what` from `low` to `high`."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a number of {what}, got {text[:40]!r}") from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"between {low} and {high}, got {value}")
        return value

    return parse


MAX_SEARCH_SAMPLES = 10_000_000
worker_count = count(1, 1024, "workers")  # an argparse type: a number of worker processes

# The flags several commands share: one meaning, one help text (each command may add what it
# applies to after the text). tests/apps/test_flags.py holds the commands and the README to them.
SHARED_HELP = {
    "--out": "the folder the outputs go into, all written together",
    "--set": "override a scenario field (repeatable), e.g. pushes[0].peak_N=20",
    "--json": "print the result as JSON instead of the table",
    "--workers": "run the simulations on a LocalCluster of this many worker processes (default: one per core)",
    "--scheduler": "run the simulations on this running Dask scheduler (tcp://HOST:PORT) instead",
    "--quick": "a shorter variant",
}


def add_out_argument(parser, default: str | None, *, shown: str | None = None) -> None:
    """--out DIR: the folder the outputs go into (`default`; None: the command derives it, `shown` says how)."""
    parser.add_argument("--out", metavar="DIR", default=default,
                        help=f"{SHARED_HELP['--out']} (default: {shown or default})")  # fmt: skip


def add_set_argument(parser, *, scope: str = "", dest: str = "set") -> None:
    """--set PATH=VALUE (repeatable): an override of a scenario field; `scope` says of which scenarios."""
    parser.add_argument("--set", dest=dest, action="append", default=[], metavar="PATH=VALUE",
                        help=SHARED_HELP["--set"] + (f"; {scope}" if scope else ""))  # fmt: skip


def add_json_argument(parser, *, what: str = "") -> None:
    """--json: print the result (`what`) as JSON instead of the table."""
    parser.add_argument("--json", action="store_true", help=SHARED_HELP["--json"] + (f" ({what})" if what else ""))


def json_text(obj) -> str:
    """`obj` as the indented JSON the commands print (NaN and infinities as null, as in their files)."""
    return json.dumps(finite_json(obj), indent=2, allow_nan=False)


@contextlib.contextmanager
def json_stdout(json_: bool):
    """Inside, with --json, everything printed goes to stderr (the command's lines, the study runner's
    progress) and the stream yielded is the real stdout, for the JSON alone; without, stdout itself."""
    if not json_:
        yield sys.stdout
        return
    stdout = sys.stdout
    with contextlib.redirect_stdout(sys.stderr):
        yield stdout


def json_result(json_: bool, compute: Callable[[], object]):
    """`compute()`, inside `json_stdout(json_)`; then, with --json, its result as JSON on stdout (the
    only thing there); returns the result."""
    with json_stdout(json_) as stdout:
        result = compute()
    if json_:
        print(json_text(result), file=stdout)
    return result


def add_quick_argument(parser, *, what: str) -> None:
    """--quick: the command's shorter variant, `what` it is."""
    parser.add_argument("--quick", action="store_true", help=f"{SHARED_HELP['--quick']}: {what}")


def add_cluster_arguments(parser) -> None:
    """--workers N and --scheduler ADDRESS, the options of every command that runs its simulations on
    Dask (`kernel_drake.studies.runner.cluster_client`): where they run."""
    parser.add_argument("--workers", type=worker_count, help=SHARED_HELP["--workers"])
    parser.add_argument("--scheduler", metavar="ADDRESS", help=SHARED_HELP["--scheduler"])


def check_cluster_arguments(parser, args) -> None:
    """--workers and --scheduler are one or the other: a running cluster has its own workers."""
    if getattr(args, "scheduler", None) and getattr(args, "workers", None):
        parser.error("--workers: a running cluster (--scheduler) has its own workers")


def add_search_arguments(parser, *, samples: int, seed: int, samples_help: str = "candidate postures drawn"):
    """Add --samples and --seed, the options of the seeded searches over postures (choose-start,
    choose-start-arm8, start-sensitivity), to `parser`; returns it."""
    samples_type = count(1, MAX_SEARCH_SAMPLES, "samples")
    parser.add_argument("--samples", type=samples_type, default=samples, help=f"{samples_help} (default: %(default)s)")
    parser.add_argument("--seed", type=int, default=seed, help="seed of the random search (default: %(default)s)")
    return parser


def add_scenario_set_arguments(parser, *, kind: str, out: str):
    """--out, --scenarios and --set, the options of the commands that run a set of shipped
    scenarios (diagrams/<kind>_*.yaml by default); returns `parser`."""
    add_out_argument(parser, out)
    parser.add_argument(
        "--scenarios", nargs="+", help=f"{kind} scenario files or shipped names (default: diagrams/{kind}_*.yaml)"
    )
    add_set_argument(parser, scope="in every scenario")
    return parser
